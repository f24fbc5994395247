#!/usr/bin/python3
"""Plots freefloat-jitter's merged latency histograms.

usage: /usr/bin/python3 jitter_plot.py jitter_hist.csv jitter.png [TITLE]
The CSV has columns latency_us,firmware,cyclictest (1 us bins) and a last 'overflow' row.
Left: the histograms re-binned on a logarithmic latency axis (the tail spans three decades).
Right: the fraction of cycles whose latency exceeds x (1 - CDF), where p99 and p99.9 read off as
the crossings of 1e-2 and 1e-3.
"""
import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    src, dst = sys.argv[1], sys.argv[2]
    title = sys.argv[3] if len(sys.argv) > 3 else "wake-up latency"
    us, series = [], {"firmware": [], "cyclictest": []}
    over = {"firmware": 0, "cyclictest": 0}
    with open(src, newline="") as f:
        for row in csv.DictReader(f):
            if row["latency_us"] == "overflow":
                over = {k: int(row[k]) for k in over}
                continue
            us.append(int(row["latency_us"]))
            for k in series:
                series[k].append(int(row[k]))
    top = max([u for i, u in enumerate(us) if any(series[k][i] for k in series)] or [1]) + 1
    edges = [1.0]
    while edges[-1] < top:
        edges.append(edges[-1] * 1.1)
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.8))
    styles = {"firmware": ("firmware loop", "tab:blue"), "cyclictest": ("cyclictest", "tab:orange")}
    for k, counts in series.items():
        total = sum(counts) + over[k]
        if total == 0:
            continue
        label, color = styles[k]
        binned = [0] * (len(edges) - 1)
        for u, c in zip(us, counts):
            if c:
                i = 0 if u < 1 else min(len(binned) - 1, int(math.log(u) / math.log(1.1)))
                binned[i] += c
        ax.stairs(binned, edges, label=f"{label} ({total} cycles)", color=color, linewidth=1.3)
        xs, ys, above = [], [], total
        for u, c in zip(us, counts):
            above -= c
            if c:
                xs.append(max(u, 1) + 1)
                ys.append(above / total)
        bx.step(xs, [max(y, 0.5 / total) for y in ys], where="post", label=label, color=color, linewidth=1.3)
    for a in (ax, bx):
        a.set_xscale("log")
        a.set_yscale("log")
        a.set_xlabel("wake-up latency (us)")
        a.grid(True, which="both", alpha=0.3)
        a.legend()
    ax.set_ylabel("cycles per bin (bins 10 % wide)")
    bx.set_ylabel("fraction of cycles above")
    for p in (1e-2, 1e-3):
        bx.axhline(p, color="grey", linewidth=0.8, linestyle=":")
    note = ""
    if over["firmware"] or over["cyclictest"]:
        note = f" (beyond the range: firmware {over['firmware']}, cyclictest {over['cyclictest']})"
    fig.suptitle(title + note, fontsize=10)
    fig.tight_layout()
    fig.savefig(dst, dpi=110)


if __name__ == "__main__":
    main()
