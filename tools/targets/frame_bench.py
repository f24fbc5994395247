#!/usr/bin/env python3
"""Runs the bare-metal frame-bench image (N = 7) under qemu-system-arm -M mps2-an500 with
semihosting and -icount shift=0 on stored configurations, and prints its instructions per outer
frame with each null-space term at each pose (the image's kPoses: far from and near the
singularity) as a table against the 300 000-cycle budget of a 1 ms frame of a
300 MHz Cortex-M7 (one instruction taken as one cycle, as tools/targets/run_replay.py does).

The configurations are either given (CFG ...) or written first from a scenario in both input
modes: --scenario sim/scenarios/arm7_singular.yaml --freefloat build/host/tools/freefloat/freefloat
(`freefloat config SCENARIO --mode M --out CFG`, into --out-dir). Exit status: the image's
(0 = every timed frame was an outer frame that returned kOk).

usage: frame_bench.py ELF [CFG ...] [--scenario YAML --freefloat BIN [--out-dir DIR]]
                      [--qemu qemu-system-arm] [--timeout S] [--json OUT]
"""
import argparse
import json
import os
import re
import subprocess
import sys
import tempfile

BUDGET = 300_000  # cycles per 1 ms frame at 300 MHz
GOAL = 0.10       # the velocity-input outer frame's share of it


def write_configs(freefloat, scenario, out_dir):
    paths = []
    for mode in ("velocity", "torque"):
        path = os.path.join(out_dir, f"frame_bench_{mode}.cfg")
        subprocess.run([freefloat, "config", scenario, "--mode", mode, "--out", path], check=True)
        paths.append(path)
    return paths


def print_table(rows):
    print("\n| input | null-space term | pose | instructions min | median | max | median / none | "
          "% of 300 000 cycles (median) | (max) |")
    print("|---|---|---|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        none = next((x for x in rows if x["mode"] == r["mode"] and x["pose"] == r["pose"] and x["variant"] == "none"),
                    None)
        ratio = f"{r['median'] / none['median']:.2f}" if none else "-"
        print(f"| {r['mode']} | {r['variant']} | {r['pose']} | {r['min']} | {r['median']} | {r['max']} | {ratio} | "
              f"{100 * r['median'] / BUDGET:.2f} % | {100 * r['max'] / BUDGET:.2f} % |")
    for r in rows:
        if r["mode"] == "velocity":
            verdict = "within" if r["max"] <= GOAL * BUDGET else "OVER"
            print(f"velocity {r['variant']} at {r['pose']}: max {r['max']} instructions, {verdict} the goal of "
                  f"{int(GOAL * BUDGET)} ({100 * GOAL:.0f} %)")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("elf")
    ap.add_argument("configs", nargs="*")
    ap.add_argument("--scenario")
    ap.add_argument("--freefloat")
    ap.add_argument("--out-dir")
    ap.add_argument("--qemu", default="qemu-system-arm")
    ap.add_argument("--timeout", type=float, default=600)
    ap.add_argument("--json")
    a = ap.parse_args()
    configs = list(a.configs)
    if a.scenario:
        if not a.freefloat:
            ap.error("--scenario needs --freefloat (the host build's freefloat program)")
        out_dir = a.out_dir or tempfile.mkdtemp(prefix="frame_bench_")
        os.makedirs(out_dir, exist_ok=True)
        configs += write_configs(a.freefloat, a.scenario, out_dir)
    if not configs:
        ap.error("give CFG files or --scenario")
    args = ",".join(f"arg={c}" for c in configs)
    cmd = [a.qemu, "-M", "mps2-an500", "-nographic", "-monitor", "none", "-serial", "none", "-icount", "shift=0",
           "-semihosting-config", f"enable=on,target=native,arg=freefloat-frame-bench,{args}", "-kernel", a.elf]
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=a.timeout)
    except subprocess.TimeoutExpired:
        print(f"frame-bench: qemu did not finish in {a.timeout} s")
        return 3
    sys.stdout.write(p.stdout)
    sys.stdout.write(p.stderr)
    rows = [{"mode": m.group(1), "variant": m.group(2), "pose": m.group(3), "n": int(m.group(4)),
             "min": int(m.group(5)), "median": int(m.group(6)), "max": int(m.group(7))}
            for m in re.finditer(r"frame: (\w+) (\w+) (\w+) n=(\d+) instructions min (\d+) median (\d+) max (\d+)",
                                 p.stdout)]
    if rows:
        print_table(rows)
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"status": p.returncode, "budget": BUDGET, "rows": rows, "output": p.stdout}, f, indent=1)
    print(f"frame-bench: qemu exit status {p.returncode} ({'PASS' if p.returncode == 0 else 'FAIL'})")
    return p.returncode


if __name__ == "__main__":
    sys.exit(main())
