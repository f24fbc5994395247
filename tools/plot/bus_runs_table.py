#!/usr/bin/python3
"""The table of the 7-joint CAN runs written by tools/arm7_buses.sh.

    tools/plot/bus_runs_table.py OUT_DIR

For every <scenario>-<layout>-<mode> run: how it ended, its buses' loads and latest frames after
SYNC (from summary.json), and max |Δ eP_norm| and |Δq| against <scenario>-direct-<mode>
(log.csv, row by row). Exit 1 if a run did not end nominal, if a bus's load is above 80 % or a
cycle's last RPDO is after 1000 us; exit 2 if a run is missing.
"""
import csv
import json
import sys
from pathlib import Path


def log(path):
    with (path / "log.csv").open() as f:
        rows = list(csv.reader(f))
    return rows[0], [[float(v) for v in r] for r in rows[1:]]


def differences(ref, run):
    (h, a), (_, b) = log(ref), log(run)
    if len(a) != len(b):
        raise SystemExit(f"bus_runs_table: error: {run}: {len(b)} rows, the reference {len(a)}")
    ep = h.index("eP_norm")
    qs = [i for i, name in enumerate(h) if name.startswith("q") and name[1:].isdigit()]
    d_ep = max(abs(x[ep] - y[ep]) for x, y in zip(a, b))
    d_q = max(abs(x[i] - y[i]) for x, y in zip(a, b) for i in qs)
    return d_ep, d_q, max(y[ep] for y in b)


def main(argv):
    if len(argv) != 1:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    out = Path(argv[0])
    bad = False
    print("| scenario | layout | input | ended | max ‖e_P‖ mm | max Δ‖e_P‖ vs no bus µm | max Δq µrad | bus: load %, last TPDO / RPDO µs |")
    print("|---|---|---|---|---|---|---|---|")
    for scenario in ("arm7_reach", "arm7_wide"):
        for layout in ("arm7_three_classic", "arm7_fd"):
            for mode in ("torque", "velocity"):
                run = out / f"{scenario}-{layout}-{mode}"
                ref = out / f"{scenario}-direct-{mode}"
                if not (run / "summary.json").exists() or not (ref / "log.csv").exists():
                    print(f"bus_runs_table: error: {run} or {ref} is missing", file=sys.stderr)
                    return 2
                s = json.loads((run / "summary.json").read_text())
                d_ep, d_q, max_ep = differences(ref, run)
                buses = s["can"]["buses"]
                text = "; ".join(f"{b['name']} {100 * b['load']:.1f}, {b['max_last_tpdo_us']:.0f} / {b['max_last_rpdo_us']:.0f}"
                                 for b in buses)
                ended = s["outcome"]["final_mode"]
                bad = bad or ended != "nominal" or any(b["load"] > 0.8 or b["max_last_rpdo_us"] > 1000 for b in buses)
                print(f"| {scenario} | {layout} | {mode} | {ended} | {1e3 * max_ep:.3f} | {1e6 * d_ep:.1f} | {1e6 * d_q:.1f} | {text} |")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
