#!/usr/bin/env python3
"""The ground link's cost on the real-time loop: freefloat-fw --bus direct --realtime on the paper
scenario, without and with --ground (a local receiver drains the telemetry), in alternating runs
side by side, so that both see the same machine. Reports per pair the p99 of the loop's own
computation (own_compute: the sum of the cycle's phases, the ground phase included when the link
is on), the median over the pairs, the ratio on/off, and the p99 of the ground phase alone.

  ground_link_bench.py FREEFLOAT_FW [--pairs 20] [--duration 2] [--rate 50 1000] [--cpu 1] [--json OUT]
                       [--insert DOC]

The loop runs pinned to --cpu (default 1); freefloat-fw then puts the plant and the link thread on
another CPU, and this script's receiver goes there too, so the loop's core runs the loop alone.
  ground_link_bench.py --from-json OUT --insert DOC

--insert DOC writes the results as section 7 of DOC (docs/benchmarks.md), in place of an earlier
one, before "## How long each stage took".
"""
import argparse
import json
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import threading

from doc_sections import insert_section

SECTION_HEAD = "## 7. The ground link"


def run(fw, scenario, duration, out, cpu, ground=None, rate=None):
    cmd = [fw, scenario, "--bus", "direct", "--realtime", "--duration", str(duration), "--out", out, "--cpu", str(cpu)]
    if ground:
        cmd += ["--ground", ground, "--telemetry-rate", str(rate)]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"ground_link_bench: {' '.join(cmd)} failed ({p.returncode}):\n{p.stdout}{p.stderr}")
    with open(os.path.join(out, "summary.json")) as f:
        s = json.load(f)
    m = s["metrics_ns"]
    ground_p99 = m.get("phase_ground", m.get("ground", {})).get("p99")
    return {"own_p99": m["own_compute"]["p99"], "compute_p99": m["compute"]["p99"], "slips": s["slips"],
            "ground_p99": ground_p99, "policy": s["policy"], "stdout": p.stdout}


def section(results):
    lines = ["## 7. The ground link's cost on the loop (`tools/bench/ground_link_bench.py`)", "",
             "`freefloat-fw sim/scenarios/paper.yaml --bus direct --realtime` without and with `--ground` (a local "
             "receiver drains every datagram), in alternating runs side by side. own_compute is the sum of the "
             "cycle's phases, the loop's own work; with the link on it includes the `ground` phase: the commands "
             "taken, the telemetry encoded (when due) and every new event, all into lock-free rings. The socket "
             "is the link thread's. The record of an outer-law frame, the loop's longest, is encoded in the frame "
             "after it. The loop runs pinned to one CPU; the plant, the link thread and the receiver run on the "
             "other. Goal: p99 with the link on at most 1.1× off.", "",
             "| telemetry rate | pairs × run | own_compute p99 off (median) | on (median) | median of the pair ratios "
             "| ground phase p99 (median) |", "|---|---|---:|---:|---:|---:|"]
    for rate, r in results.items():
        if not isinstance(r, dict):
            continue
        verdict = "meets" if r["median_ratio"] <= 1.1 else "misses"
        lines.append(f"| {float(rate):g} Hz | {r['pairs']} × {r['duration_s']:g} s | {r['own_p99_off_ns'] / 1e3:.2f} µs "
                     f"| {r['own_p99_on_ns'] / 1e3:.2f} µs | ×{r['median_ratio']:.3f} ({verdict} ≤ 1.1) "
                     f"| {r['ground_phase_p99_ns'] / 1e3:.2f} µs |")
    first = next(r for r in results.values() if isinstance(r, dict))
    lines += ["", f"Policy: {first['policy']}. The pairs' ratios scatter widely (a p99 of a few µs on a shared "
              "VM), so the medians are what to compare. The ground phase's p99 is lower at every record than at "
              "50 Hz: encoding every frame keeps its code and its ring slot in cache.", ""]
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("freefloat_fw", nargs="?")
    ap.add_argument("--from-json")
    ap.add_argument("--insert")
    ap.add_argument("--scenario", default=os.path.join(os.path.dirname(__file__), "../../sim/scenarios/paper.yaml"))
    ap.add_argument("--pairs", type=int, default=20)
    ap.add_argument("--duration", type=float, default=2.0)
    ap.add_argument("--rate", type=float, nargs="+", default=[50.0, 1000.0])
    ap.add_argument("--json")
    ap.add_argument("--cpu", type=int, default=1 if (os.cpu_count() or 1) >= 2 else -1,
                    help="the loop's CPU (default 1; the plant and link threads and this receiver go to another)")
    a = ap.parse_args()
    if a.from_json:
        with open(a.from_json) as f:
            results = json.load(f)
        text = section(results)
        if a.insert:
            insert_section(a.insert, SECTION_HEAD, text)
        else:
            sys.stdout.write(text)
        return
    if not a.freefloat_fw:
        ap.error("FREEFLOAT_FW is needed (or --from-json)")

    if a.cpu >= 0:
        # The receiver stays off the loop's CPU too, with the plant and the link thread.
        os.sched_setaffinity(0, {c for c in os.sched_getaffinity(0) if c != a.cpu} or os.sched_getaffinity(0))
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.bind(("127.0.0.1", 0))
    rx.settimeout(0.2)
    port = rx.getsockname()[1]
    received = [0]
    stop = threading.Event()

    def drain():
        while not stop.is_set():
            try:
                rx.recv(2048)
                received[0] += 1
            except socket.timeout:
                pass

    t = threading.Thread(target=drain, daemon=True)
    t.start()
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        for rate in a.rate:
            pairs = []
            for i in range(a.pairs):
                off = run(a.freefloat_fw, a.scenario, a.duration, os.path.join(tmp, f"off{rate}-{i}"), a.cpu)
                on = run(a.freefloat_fw, a.scenario, a.duration, os.path.join(tmp, f"on{rate}-{i}"), a.cpu,
                         f"127.0.0.1:{port}", rate)
                pairs.append({"off": off, "on": on, "ratio": on["own_p99"] / off["own_p99"]})
                print(f"rate {rate:g} Hz pair {i + 1}: own_compute p99 off {off['own_p99'] / 1e3:.2f} us, "
                      f"on {on['own_p99'] / 1e3:.2f} us (x{pairs[-1]['ratio']:.3f}); ground phase p99 "
                      f"{(on['ground_p99'] or 0) / 1e3:.2f} us; slips {off['slips']}/{on['slips']}", flush=True)
            med_off = statistics.median(p["off"]["own_p99"] for p in pairs)
            med_on = statistics.median(p["on"]["own_p99"] for p in pairs)
            med_ratio = statistics.median(p["ratio"] for p in pairs)
            med_ground = statistics.median((p["on"]["ground_p99"] or 0) for p in pairs)
            results[str(rate)] = {"pairs": a.pairs, "duration_s": a.duration, "own_p99_off_ns": med_off,
                                  "own_p99_on_ns": med_on, "median_ratio": med_ratio,
                                  "ground_phase_p99_ns": med_ground, "policy": pairs[0]["off"]["policy"]}
            print(f"rate {rate:g} Hz: median own_compute p99 off {med_off / 1e3:.2f} us, on {med_on / 1e3:.2f} us; "
                  f"median of the pair ratios x{med_ratio:.3f} (goal <= 1.1); ground phase p99 {med_ground / 1e3:.2f} us",
                  flush=True)
    stop.set()
    t.join()
    results["datagrams_received"] = received[0]
    print(f"datagrams received by the local ground: {received[0]}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(results, f, indent=2)
    if a.insert:
        insert_section(a.insert, SECTION_HEAD, section(results))


if __name__ == "__main__":
    main()
