#!/usr/bin/env python3
"""The processor-in-the-loop section of docs/benchmarks.md: instructions per 1 ms frame of the
controller application in freefloat-fw.elf on the emulated Cortex-M7 (qemu -icount shift=0: one
instruction per ns of emulated time, read off the CMSDK timer), from the pil.json that
tools/targets/pil.sh writes for each input mode.

  pil_section.py TORQUE_DIR VELOCITY_DIR [--out FILE | --insert DOC]     (each DIR holds pil.json)

--insert DOC puts the section into DOC (docs/benchmarks.md) in place of an earlier one, before
section 7 or "## How long each stage took".
"""
import argparse
import json
import os
import sys

from doc_sections import insert_section

ROWS = [("step outer", "compute (Executive step + RPDOs out), outer-law frame"),
        ("step inner", "compute, inner frame"),
        ("receive outer", "receive (UART drain, slcan decode, master), outer-law frame"),
        ("receive inner", "receive, inner frame"),
        ("cycle outer", "whole cycle (receive + compute), outer-law frame"),
        ("cycle inner", "whole cycle, inner frame")]
CORE_HZ = 300e6  # a 300 MHz Cortex-M7: 300 000 cycles per 1 ms frame, at one instruction a cycle


def load(d):
    path = os.path.join(d, "pil.json")
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        sys.exit(f"pil_section.py: {path}: {e}")


def num(n):
    return f"{n:,}".replace(",", " ")


def cell(t):
    return f"{num(t['min'])} / {num(t['mean'])} / {num(t['max'])}"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("torque")
    ap.add_argument("velocity")
    ap.add_argument("--out")
    ap.add_argument("--insert")
    a = ap.parse_args()
    runs = {"torque": load(a.torque), "velocity": load(a.velocity)}
    lines = ["## 6. The controller application on the emulated Cortex-M7 (`tools/targets/pil.sh`)", "",
             "`freefloat-fw.elf` (N = 3) closed in the loop with `freefloat-sim` over the image's UART (slcan), "
             "the paper scenario; instructions per 1 ms frame under `qemu-system-arm -M mps2-an500 -icount shift=0` "
             "(exact: one instruction per ns of emulated time, from the CMSDK timer around each part), min / mean / max "
             "over the run's frames.", "",
             "| part of the frame | torque input | velocity input |", "|---|---:|---:|"]
    for key, name in ROWS:
        t, v = runs["torque"]["instructions"].get(key), runs["velocity"]["instructions"].get(key)
        if t and v:
            lines.append(f"| {name} | {cell(t)} | {cell(v)} |")
    worst = max(r["instructions"]["cycle inner"]["max"] for r in runs.values())
    worst = max(worst, max(r["instructions"]["cycle outer"]["max"] for r in runs.values()))
    lines += ["", f"Worst whole frame: {num(worst)} instructions, {100 * worst / (CORE_HZ * 1e-3):.1f} % of a 300 MHz "
              "core's 300 000 cycles.", ""]
    for m, r in runs.items():
        res = r["results"]
        lines.append(f"- {m}: {r['frames']} frames, start-up {r['startup_ms']} ms, stack high-water mark "
                     f"{r['stack_high_water_bytes']} B, link errors {r['link_errors']}; max ‖e_P‖ "
                     f"{1e3 * res['max_position_error_m']['pil']:.6f} mm (host virtual bus: "
                     f"{1e3 * res['max_position_error_m']['host_virtual']:.6f} mm), wall time "
                     f"{r['wall_time_s']['pil_run']:.0f} s.")
    text = "\n".join(lines) + "\n"
    if a.insert:
        insert_section(a.insert, "## 6. The controller application", text,
                       before=("## 7. ", "## How long each stage took"))
    elif a.out:
        with open(a.out, "w") as f:
            f.write(text)
    else:
        sys.stdout.write(text)


if __name__ == "__main__":
    main()
