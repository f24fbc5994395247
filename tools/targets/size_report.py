#!/usr/bin/env python3
"""Size report of a bare-metal image and its budget check (the budgets of N = 3, for every image).

  flash      = text (.vectors, .text with .rodata, .ARM.exidx) + the initial values of .data/.tdata
  static RAM = data (.data, .tdata) + bss (.tbss, .bss)
  stack      = its own region (mps2_an500.ld); the worst case along the call graph comes from
               stack_usage.py (--stack-json).

usage: size_report.py ELF [--joints N] [--flash-budget KiB] [--ram-budget KiB] [--stack-json FILE] [--json FILE]
"""
import argparse
import json
import subprocess
import sys

TEXT = {".vectors", ".text", ".ARM.exidx"}
DATA = {".data", ".tdata"}
BSS = {".tbss_space", ".bss"}  # .tbss_space is the room for .tbss (which itself takes no address space)
STACK = {".stack"}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("elf")
    ap.add_argument("--size", default="arm-none-eabi-size")
    ap.add_argument("--flash-budget", type=float, default=256)
    ap.add_argument("--ram-budget", type=float, default=64)
    ap.add_argument("--stack-json")
    ap.add_argument("--json")
    ap.add_argument("--joints", type=int, default=3, help="N of the image, for the report (default 3)")
    a = ap.parse_args()
    out = subprocess.run([a.size, "-A", a.elf], check=True, capture_output=True, text=True).stdout
    sec = {}
    for line in out.splitlines():
        p = line.split()
        if len(p) == 3 and p[0].startswith(".") and p[1].isdigit():
            sec[p[0]] = int(p[1])
    text = sum(v for k, v in sec.items() if k in TEXT)
    data = sum(v for k, v in sec.items() if k in DATA)
    bss = sum(v for k, v in sec.items() if k in BSS)
    stack_region = sum(v for k, v in sec.items() if k in STACK)
    flash, ram = text + data, data + bss
    fb, rb = int(a.flash_budget * 1024), int(a.ram_budget * 1024)
    worst = None
    if a.stack_json:
        with open(a.stack_json) as f:
            roots = json.load(f)["roots"]
        worst = {r["root"]: r["bytes"] for r in roots}

    def kib(b):
        return f"{b / 1024:.1f} KiB"

    print(f"| image (N = {a.joints}) | text | data | bss | flash (text + data) | static RAM (data + bss) | stack region |")
    print(f"|---|---:|---:|---:|---:|---:|---:|")
    print(f"| {a.elf.rsplit('/', 1)[-1]} | {text} | {data} | {bss} | {flash} ({kib(flash)}) | {ram} ({kib(ram)}) | "
          f"{stack_region} |")
    print(f"| budget | | | | {fb} (256 KiB): {100 * flash / fb:.1f} % used, {kib(fb - flash)} free | "
          f"{rb} (64 KiB): {100 * ram / rb:.1f} % used, {kib(rb - ram)} free | |")
    if worst:
        for root, b in worst.items():
            print(f"worst-case stack, {root}: {b} bytes ({100 * b / max(stack_region, 1):.1f} % of the {stack_region}-byte region)")
    ok = flash <= fb and ram <= rb and (not worst or max(worst.values()) <= stack_region)
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"text": text, "data": data, "bss": bss, "flash": flash, "static_ram": ram,
                       "stack_region": stack_region, "flash_budget": fb, "ram_budget": rb, "stack": worst}, f, indent=1)
    print("size budgets: " + ("OK" if ok else "EXCEEDED"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
