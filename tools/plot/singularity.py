#!/usr/bin/python3
"""The singularity figure from a freefloat-singularity output directory.

    singularity.py DIR --out FIGURE.png

DIR holds transpose-velocity.csv, rmrc.csv (and transpose-torque.csv, optional) and
summary.json, as written by `freefloat-singularity SCENARIO --out DIR`.  The figure has,
against time: sigma_min of the task rows of J*, the joint-velocity demand ||dq_d|| (the
RMRC baseline's before and after its clip), the tracking error ||e_P||, and the applied
joint torque ||tau||.  It also prints the side-by-side numbers.

Uses Debian's python3-matplotlib/python3-numpy, hence the /usr/bin/python3 shebang.
"""

import argparse
import csv
import json
import math
import os
import sys

try:
    import numpy as np
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError as exc:
    sys.exit(f"singularity: error: {exc}; use the interpreter that has Debian's "
             "python3-matplotlib and python3-numpy, e.g. /usr/bin/python3")

REQUIRED = ["t", "sigma_min", "eP_norm", "demand_norm", "command_norm", "dq_norm", "tau_norm", "clipped"]
LAWS = [  # file stem, label, colour, line style
    ("transpose-velocity", "transpose law (Eq. 2), velocity input", "tab:blue", "-"),
    ("transpose-torque", "transpose law (Eq. 2), torque input", "tab:cyan", "--"),
    ("rmrc", "RMRC baseline $J^{*-1}(\\dot x_d + K e)$", "tab:red", "-"),
]


class DataError(Exception):
    """A file is unusable; the message names it and what is wrong."""


def load_csv(path):
    if not os.path.isfile(path):
        raise DataError(f"{path}: no such file")
    with open(path, newline="") as f:
        reader = csv.reader(f)
        try:
            header = next(reader)
        except StopIteration:
            raise DataError(f"{path}: empty file") from None
        missing = [c for c in REQUIRED if c not in header]
        if missing:
            raise DataError(f"{path}: missing column(s) {', '.join(missing)}")
        rows = []
        for n, row in enumerate(reader, start=2):
            if len(row) != len(header):
                raise DataError(f"{path}: line {n}: {len(row)} fields, header has {len(header)}")
            try:
                rows.append([float(x) for x in row])
            except ValueError as exc:
                raise DataError(f"{path}: line {n}: {exc}") from None
    if not rows:
        raise DataError(f"{path}: no data rows")
    data = np.array(rows)
    return {name: data[:, i] for i, name in enumerate(header)}


WINDOW = 20  # rows (1 ms each) per band sample


def band(ax, t, y, colour, style, label, lw=1.3, floor=None):
    """min..max of y over windows of WINDOW rows, filled, with the max as a line: a law that
    chatters step to step (the RMRC baseline at the singularity) shows as a band."""
    n = len(y) // WINDOW * WINDOW
    if n == 0:
        return
    w = y[:n].reshape(-1, WINDOW)
    lo, hi = w.min(axis=1), w.max(axis=1)
    if floor is not None:
        lo, hi = np.maximum(lo, floor), np.maximum(hi, floor)
    tw = t[:n:WINDOW]
    ax.fill_between(tw, lo, hi, color=colour, alpha=0.25, lw=0)
    ax.plot(tw, hi, style, color=colour, lw=lw, label=label)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dir", help="freefloat-singularity output directory")
    ap.add_argument("--out", required=True, help="PNG to write")
    args = ap.parse_args()
    try:
        summary_path = os.path.join(args.dir, "summary.json")
        if not os.path.isfile(summary_path):
            raise DataError(f"{summary_path}: no such file")
        with open(summary_path) as f:
            try:
                summary = json.load(f)
            except json.JSONDecodeError as exc:
                raise DataError(f"{summary_path}: not JSON: {exc}") from None
        runs = {}
        for stem, *_ in LAWS:
            path = os.path.join(args.dir, stem + ".csv")
            if stem == "transpose-torque" and not os.path.isfile(path):
                continue
            runs[stem] = load_csv(path)
    except DataError as exc:
        sys.exit(f"singularity: error: {exc}")

    fig, axes = plt.subplots(4, 1, figsize=(9, 11), sharex=True)
    ax_s, ax_v, ax_e, ax_t = axes
    for stem, label, colour, style in LAWS:
        if stem not in runs:
            continue
        r = runs[stem]
        t = r["t"]
        band(ax_s, t, r["sigma_min"], colour, style, label, floor=1e-12)
        if stem == "rmrc":
            band(ax_v, t, r["demand_norm"], colour, style, "RMRC demand (before the clip)", floor=1e-6)
            band(ax_v, t, r["command_norm"], "darkred", ":", "RMRC command (clipped)", floor=1e-6)
        elif stem == "transpose-velocity":
            band(ax_v, t, r["demand_norm"], colour, style, label, floor=1e-6)
        else:
            band(ax_v, t, r["dq_norm"], colour, style, label + " (measured $\\dot q$)", floor=1e-6)
        band(ax_e, t, 1e3 * r["eP_norm"], colour, style, label)
        band(ax_t, t, r["tau_norm"], colour, style, label, floor=1e-3)
    for ax in (ax_s, ax_v, ax_t):
        ax.set_yscale("log")
    limits = summary["velocity_limit_rad_s"]
    ax_v.axhline(math.sqrt(sum(x * x for x in limits)), color="grey", lw=0.8, ls="--",
                 label="‖drive limits‖ (every joint at its limit: %.3g..%.3g rad/s)" % (min(limits), max(limits)))
    rm = summary["laws"]["rmrc"]
    if rm["first_clip_time_s"] is not None:
        for ax in axes:
            ax.axvline(rm["first_clip_time_s"], color="darkred", lw=0.6, ls=":")
    for ax in axes:
        ax.axvline(summary["path_duration_s"], color="k", lw=0.5, ls="-.")
        ax.grid(True, which="both", alpha=0.3)
    ax_s.set_ylabel("$\\sigma_{min}(J^*)$ (task rows)")
    ax_v.set_ylabel("$\\|\\dot q_d\\|$ [rad/s]")
    ax_e.set_ylabel("$\\|e_P\\|$ [mm]")
    ax_t.set_ylabel("$\\|\\tau\\|$ applied [N m]")
    ax_t.set_xlabel("t [s]   (bands: min..max over %d ms; dotted: first RMRC clip; dash-dot: end of the path $t_f$)" % WINDOW)
    ax_s.legend(fontsize=8, loc="lower left")
    lo, hi = ax_v.get_ylim()
    ax_v.set_ylim(lo * 1e-3, hi)  # room for the legend below the curves
    ax_v.legend(fontsize=8, loc="lower center", ncol=2)
    ax_e.legend(fontsize=8, loc="upper left")
    ax_s.set_title("Through the stretched-out arm (%s): transpose of the GJM vs. its inverse" % summary["scenario"])
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")

    # The numbers, side by side.
    names = [s for s, *_ in LAWS if s in summary["laws"]]
    laws = [summary["laws"][s] for s in names]

    def cell(x, f):
        return "–" if x is None else f % x

    print("| quantity | " + " | ".join(names) + " |")
    print("|---|" + "---:|" * len(names))
    print("| min σ_min(J*) | " + " | ".join(cell(l["min_sigma"], "%.3g") for l in laws) + " |")
    print("| peak ‖q̇_d‖ [rad/s] | " + " | ".join(cell(l["peak_demand_norm_rad_s"], "%.4g") for l in laws) + " |")
    print("| peak ‖τ‖ [N·m] | " + " | ".join(cell(l["peak_tau_norm_nm"], "%.4g") for l in laws) + " |")
    print("| max ‖e_P‖ [mm] | " + " | ".join(cell(1e3 * l["max_eP_m"], "%.2f") for l in laws) + " |")
    print("| ‖e_P‖ at the end [mm] | " + " | ".join(cell(1e3 * l["eP_at_end_m"], "%.2f") for l in laws) + " |")
    print("| clipped law steps | " + " | ".join("%d of %d" % (l["clipped_steps"], l["law_steps"]) for l in laws) + " |")


if __name__ == "__main__":
    main()
