#!/usr/bin/env python3
"""Writes docs/benchmarks.md from the outputs of tools/bench/run_all.sh (its --out directory).

Every number in the page comes from that directory; nothing is typed in by hand. The goals are the
ones set for them, each with MET or MISSED by how much.
"""
import argparse
import glob
import json
import os
import platform
import re
import subprocess
import sys

# The goals.
OUTER_GOAL_NS = 5000.0
INNER_GOAL_NS = 2000.0
KDL_GOAL = 5.0
RTF_GOAL = 100.0
JITTER_GOAL = 1.2


def read(path, default=""):
    try:
        with open(path, errors="replace") as f:
            return f.read()
    except OSError:
        return default


def fmt_ratio(v):
    """A ratio of jitter.json (a number, or null when cyclictest gave none) as the tables show it."""
    return "n/a" if v is None else f"{float(v):.2f}"


def load_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


# ---- Machine ----
def machine(out):
    cpuinfo = read("/proc/cpuinfo")
    model = re.search(r"^model name\s*:\s*(.*)$", cpuinfo, re.M)
    flags = re.search(r"^flags\s*:\s*(.*)$", cpuinfo, re.M)
    mhz = re.search(r"^cpu MHz\s*:\s*(.*)$", cpuinfo, re.M)
    logical = len(re.findall(r"^processor\s*:", cpuinfo, re.M))
    online = read("/sys/devices/system/cpu/online").strip()
    uname_v = platform.uname().version
    if "PREEMPT_RT" in uname_v:
        preempt = "PREEMPT_RT"
    elif "PREEMPT_DYNAMIC" in uname_v:
        preempt = "PREEMPT_DYNAMIC (voluntary/full chosen at boot)"
    elif "PREEMPT" in uname_v:
        preempt = "PREEMPT (full)"
    else:
        preempt = "none/voluntary"
    dyn = read("/sys/kernel/debug/sched/preempt").strip()
    if dyn:
        preempt += f"; sched/preempt: {dyn}"
    rt = read("/sys/kernel/realtime").strip()
    clock = read("/sys/devices/system/clocksource/clocksource0/current_clocksource").strip()
    avail = read("/sys/devices/system/clocksource/clocksource0/available_clocksource").strip()
    try:
        cxx = subprocess.run(["c++", "--version"], capture_output=True, text=True).stdout.splitlines()[0]
    except (OSError, IndexError):
        cxx = "?"
    start = read(os.path.join(out, "start.txt")).split("\n")
    end = read(os.path.join(out, "end.txt")).split("\n")
    hyper = flags and " hypervisor" in " " + flags.group(1)
    rows = [
        ("CPU", (model.group(1) if model else "?") + (f" ({float(mhz.group(1)):.0f} MHz)" if mhz else "")),
        ("cores", f"{logical} logical CPUs (online {online})" + ("; a virtual machine (hypervisor flag)" if hyper else "")),
        ("kernel", f"{platform.release()} ({uname_v})"),
        ("preemption model", preempt),
        ("/sys/kernel/realtime", rt if rt else "absent (not a PREEMPT_RT kernel)"),
        ("clock source", f"{clock} (available: {avail})"),
        ("compiler", cxx + ", CMake Release (-O3), no -march"),
        ("load average at start / end", f"{' '.join(start[1].split()[:3]) if len(start) > 1 else '?'} / "
                                         f"{' '.join(end[1].split()[:3]) if len(end) > 1 else '?'}"),
    ]
    return start[0] if start else "?", rows


# ---- Google Benchmark ----
def microbench(out):
    data = load_json(os.path.join(out, "microbench.json")) or {}
    res = {}
    for b in data.get("benchmarks", []):
        name = b.get("run_name", b["name"])
        agg = b.get("aggregate_name", "")
        if b.get("error_occurred"):
            res.setdefault(name, {})["error"] = b.get("error_message", "error")
            continue
        scale = {"ns": 1.0, "us": 1e3, "ms": 1e6, "s": 1e9}[b.get("time_unit", "ns")]
        entry = res.setdefault(name, {})
        key = agg or "single"
        entry[key] = {"real": b["real_time"] * scale, "cpu": b["cpu_time"] * scale}
        for c in ("writes_per_iter",):
            if c in b:
                entry[c] = b[c]
    return data.get("context", {}), res


def t(res, name, stat="median", kind="cpu"):
    e = res.get(name, {})
    v = e.get(stat) or e.get("single")
    return v[kind] if v else None


def fmt_ns(v):
    if v is None:
        return "–"
    if v >= 10000:
        return f"{v / 1000:.1f} µs"
    if v >= 1000:
        return f"{v / 1000:.2f} µs"
    return f"{v:.0f} ns"


def physics_step_text():
    """The RK4 step of sim/scenarios/paper.yaml, as text ("0.5 ms"), read from the file."""
    path = os.path.join(os.path.dirname(__file__), "..", "..", "sim", "scenarios", "paper.yaml")
    m = re.search(r"^\s*physics_dt:\s*([0-9.eE+-]+)", read(path), re.M)
    if not m:
        return "the scenario's physics_dt"
    dt = float(m.group(1))
    return f"{dt * 1e3:g} ms"


def fmt_int(v):
    return "–" if v is None else f"{v:,.0f}"


# ---- Verdicts ----
def verdict_at_most(measured, goal, unit_fmt):
    if measured is None:
        return "NOT MEASURED"
    if measured <= goal:
        return f"**MET** ({unit_fmt(measured)} ≤ {unit_fmt(goal)})"
    return f"**MISSED** by {unit_fmt(measured - goal)} ({measured / goal:.2f}× the goal)"


def verdict_at_least(measured, goal, what="×"):
    if measured is None:
        return "NOT MEASURED"
    if measured >= goal:
        return f"**MET** ({measured:.1f}{what} ≥ {goal:g}{what})"
    return f"**MISSED** by a factor {goal / measured:.2f} ({measured:.2f}{what} of {goal:g}{what})"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", required=True)
    ap.add_argument("--doc", required=True)
    ap.add_argument("--jitter-seconds", default="30")
    ap.add_argument("--repetitions", default="10")
    ap.add_argument("--min-time", default="0.05")
    a = ap.parse_args()
    out = a.out
    date, mrows = machine(out)
    context, mb = microbench(out)
    pieces = (load_json(os.path.join(out, "callgrind", "pieces.json")) or {}).get("pieces", {})
    steps = {m: load_json(os.path.join(out, "callgrind", f"steps-{m}.json")) for m in ("torque", "velocity")}
    runs = {b: load_json(os.path.join(out, "callgrind", f"run-{b}.json")) for b in ("direct", "virtual")}

    def ir(name):
        p = pieces.get(name)
        return p["per_call"] if p else None

    L = []
    w = L.append
    w("# Benchmarks")
    w("")
    w(f"Generated by `tools/bench/run_all.sh` on {date} (UTC); every number below is from that run, on the "
      "machine described here. Do not edit by hand: run the command again.")
    w("")
    w("Times are medians over " + a.repetitions + " repetitions of Google Benchmark (each at least "
      + a.min_time + " s, repetitions of all benchmarks randomly interleaved, so that drift in the machine's speed "
      "hits every benchmark alike). **CPU** is the thread's CPU time per call, **wall** the elapsed time; on this "
      "shared machine wall time also contains the time other tenants took the CPU away (compare the load "
      "average with the core count), so the goals are judged on CPU time, and wall time is shown beside it. "
      "`min` is the fastest repetition's wall time. Instruction counts (valgrind --tool=callgrind, exact and "
      "repeatable) are given beside the times wherever they were counted.")
    w("")
    w("## Machine")
    w("")
    w("| | |")
    w("|---|---|")
    for k, v in mrows:
        w(f"| {k} | {v} |")
    w("")

    # ---- goals ----
    outer7 = t(mb, "executive/outer_frame_velocity/N=7")
    outer7t = t(mb, "executive/outer_frame_torque/N=7")
    inner7 = t(mb, "executive/inner_frame_velocity/N=7")
    inner7t = t(mb, "executive/inner_frame_torque/N=7")

    kdl_rows = []
    for label, key in (("H_m: ChainDynParam::JntToMass", "mass"), ("c_m: ChainDynParam::JntToCoriolis", "coriolis"),
                       ("FK: ChainFkSolverPos_recursive", "fk"), ("J_m: ChainJntToJacSolver", "jacobian")):
        k_cpu, f_cpu = t(mb, f"vs_kdl/{key}/kdl"), t(mb, f"vs_kdl/{key}/freefloat")
        k_w, f_w = t(mb, f"vs_kdl/{key}/kdl", kind="real"), t(mb, f"vs_kdl/{key}/freefloat", kind="real")
        k_ir, f_ir = ir(f"vs_kdl/{key}/kdl"), ir(f"vs_kdl/{key}/freefloat")
        kdl_rows.append({
            "label": label, "key": key, "k_cpu": k_cpu, "f_cpu": f_cpu, "k_w": k_w, "f_w": f_w, "k_ir": k_ir, "f_ir": f_ir,
            "ratio": k_cpu / f_cpu if k_cpu and f_cpu else None,
            "ratio_w": k_w / f_w if k_w and f_w else None,
            "ratio_ir": k_ir / f_ir if k_ir and f_ir else None,
        })

    sim = {}
    for f in sorted(glob.glob(os.path.join(out, "sim", "*", "summary.json"))):
        tag = os.path.basename(os.path.dirname(f)).rsplit("-", 1)[0]
        s = load_json(f)
        if s:
            sim.setdefault(tag, []).append((s.get("real_time_factor", 0.0), s.get("wall_time_s", 0.0)))
    best = {tag: max(v) for tag, v in sim.items()}

    jit = load_json(os.path.join(out, "jitter", "jitter.json"))
    jit_md = read(os.path.join(out, "jitter", "jitter.md"))

    w("## Goals")
    w("")
    w("| goal | measured | verdict |")
    w("|---|---|---|")
    w(f"| outer step (the 100 Hz frame) for N = 7 ≤ 5 µs | velocity input {fmt_ns(outer7)} CPU "
      f"({fmt_ns(t(mb, 'executive/outer_frame_velocity/N=7', kind='real'))} wall); torque input {fmt_ns(outer7t)} CPU | "
      f"{verdict_at_most(outer7, OUTER_GOAL_NS, fmt_ns)} |")
    w(f"| inner step (a 1 kHz frame) for N = 7 ≤ 2 µs | velocity input {fmt_ns(inner7)} CPU "
      f"({fmt_ns(t(mb, 'executive/inner_frame_velocity/N=7', kind='real'))} wall); torque input {fmt_ns(inner7t)} CPU | "
      f"{verdict_at_most(inner7, INNER_GOAL_NS, fmt_ns)} |")
    for r in kdl_rows:
        if r["ratio"] is None:
            continue
        w(f"| ≥ 5× faster than KDL: {r['label']} | KDL/freefloat {r['ratio']:.2f}× CPU ({r['ratio_w']:.2f}× wall, "
          f"{r['ratio_ir']:.2f}× instructions) | {verdict_at_least(r['ratio'], KDL_GOAL)} |" if r["ratio_ir"] else
          f"| ≥ 5× faster than KDL: {r['label']} | {r['ratio']:.2f}× | {verdict_at_least(r['ratio'], KDL_GOAL)} |")
    if jit and jit.get("ratio", {}).get("p99") is not None:
        p99r = float(jit["ratio"]["p99"])
        slips = jit.get("slips", 0)
        own = jit.get("slips_own_compute", jit.get("overruns", slips))
        lat = jit.get("slips_latency", slips - own)
        parts = [f"p99 **MET** ({p99r:.2f}× ≤ 1.2×)" if p99r <= JITTER_GOAL else
                 f"p99 **MISSED** by a factor {p99r / JITTER_GOAL:.2f} ({p99r:.2f}× of 1.2×)"]
        parts.append("zero slips from its own computation **MET**" if own == 0 else
                     f"zero slips from its own computation **MISSED** by {own} (a cycle whose own computation, the "
                     "sum of its measured phases, was longer than the period)")
        v = "; ".join(parts)
        r = jit.get("ratio", {})
        ratios = ", ".join(f"{k} {r[k]:.2f}×" for k in ("p50", "p99", "p99_9", "max") if r.get(k) is not None)
        w(f"| firmware p99 wake-up latency within 1.2× of cyclictest's, zero slips caused by its own computation | "
          f"p99 {jit['firmware']['p99_us']:.0f} µs vs cyclictest {jit['cyclictest']['p99_us']:.0f} µs "
          f"(ratios {ratios}); {slips} slips: {own} from its own computation, {lat} from wake-up latency/preemption"
          f"{'; load average ' + jit['load_average_before'] if jit.get('load_average_before') else ''} | {v} |")
    else:
        w("| firmware p99 wake-up latency within 1.2× of cyclictest's, zero slips | – | NOT MEASURED here "
          "(see Jitter) |")
    for tag, label in (("direct-torque", "direct port, torque input"), ("direct-velocity", "direct port, velocity input"),
                       ("virtual-torque", "virtual CAN bus, torque input"), ("virtual-velocity", "virtual CAN bus, velocity input")):
        if tag in best:
            w(f"| paper scenario ≥ 100× real time in one process ({label}) | {best[tag][0]:.1f}× (best of "
              f"{len(sim[tag])}, {best[tag][1]:.2f} s for 15 s) | {verdict_at_least(best[tag][0], RTF_GOAL)} |")
    for m in ("torque", "velocity"):
        s = steps.get(m)
        if not s:
            continue
        for kind in ("outer", "inner"):
            k = s.get(kind)
            if not k:
                continue
            causes = sorted({n.split("(")[0].split("<")[0] for n, _ in k["diff_max_minus_min"][:4]})
            w(f"| the cost of a step does not depend on the data ({m} input, {kind} steps, whole paper run) | "
              f"{k['min']:,}–{k['max']:,} instructions over {k['steps'] - 1:,} steps after the first "
              f"(spread {100 * k['spread']:.2f} %) | " +
              (f"**MET** within {100 * k['spread']:.1f} %: the differences are only in "
               + ", ".join(f"`{c}`" for c in causes) + " (section 3)" if k["spread"] < 0.02 else
               f"**MISSED**: spread {100 * k['spread']:.1f} %") + " |")
    w("")
    w("Where a goal is missed, the profile that bounds it is in its section below.")
    w("")

    # ---- microbench ----
    w("## 1. Microbenchmarks (`freefloat-microbench`)")
    w("")
    w("The robots are loaded from their URDFs as the CLI loads them: N = 3 is the paper robot "
      "(`sim/robots/paper_planar.urdf`, Σ_E = `poi`), N = 7 the arm on its satellite "
      "(`sim/robots/arm7_satellite.urdf`, Σ_E = `tool`). The base pose and twist and dq are away from zero.")
    w("")
    w("| piece | what it computes | N = 3 CPU | N = 3 wall (min) | N = 3 instr. | N = 7 CPU | N = 7 wall (min) | N = 7 instr. |")
    w("|---|---|---:|---:|---:|---:|---:|---:|")
    what = {
        "fk": "FK: `update_kinematics` (link poses, CoMs, joint origins and axes, Σ_E)",
        "sincos": "&nbsp;&nbsp;part of fk: the N sin/cos pairs alone (`model/sin_cos.hpp`)",
        "inertia": "`update_inertia`: the next three in turn",
        "body_inertias": "&nbsp;&nbsp;`update_body_inertias`: every body's inertia in Σ_I (R I Rᵀ)",
        "composite_inertia": "&nbsp;&nbsp;`update_composite_inertia`: CRBA H_m, H_bm, H_b",
        "base_elimination": "&nbsp;&nbsp;`update_base_elimination`: I_c⁻¹, H_b⁻¹H_bm in closed form",
        "jstar": "J* from the kinematics: `update_inertia` + `update_generalized_jacobian`",
        "jstar_given_inertia": "J* alone: `update_generalized_jacobian` (J_m, J_b, J*)",
        "hstar_given_inertia": "H*: `update_reduced_inertia`",
        "cstar": "C*: `update_bias` (Newton-Euler c_b, c_m, then C*)",
    }
    for key, desc in what.items():
        cells = []
        for n in (3, 7):
            name = f"model/{key}/N={n}"
            cells += [fmt_ns(t(mb, name)), f"{fmt_ns(t(mb, name, kind='real'))} ({fmt_ns(t(mb, name, 'min', 'real'))})",
                      fmt_int(ir(name))]
        w(f"| {key} | {desc} | " + " | ".join(cells) + " |")
    w("")
    w("**Whole frames** of `Executive<N>::step()` on a lockstep port holding a fixed, healthy measurement; each "
      "iteration is exactly one frame (n = 1 makes every frame an outer frame, n = 2³⁰ every frame after the first "
      "an inner one: the code path of each kind is the one it has at n = 10). An outer frame reads, runs the "
      "kinematics, the inertia, J*, the law (Eq. 2), and in velocity input also H*, its factor, C* and Eq. (5); an "
      "inner frame in velocity input reads, runs the kinematics, the inertia, C* and Eq. (5) and writes q̇_d; in "
      "torque input an inner frame only reads and runs the kinematics (τ_d is held). `outer period` is 10 frames at "
      "n = 10 (one outer and nine inner). Instructions per step are the medians over the whole paper run "
      "(section 3; N = 3 only).")
    w("")
    w("| frame | N = 3 CPU | N = 3 wall (min) | N = 3 instr. | N = 7 CPU | N = 7 wall (min) |")
    w("|---|---:|---:|---:|---:|---:|")
    for key, label, mode, kind in (("outer_frame_velocity", "outer frame, velocity input", "velocity", "outer"),
                                   ("inner_frame_velocity", "inner frame, velocity input", "velocity", "inner"),
                                   ("outer_frame_torque", "outer frame, torque input", "torque", "outer"),
                                   ("inner_frame_torque", "inner frame, torque input", "torque", "inner"),
                                   ("outer_period_velocity", "outer period (10 frames), velocity input", None, None),
                                   ("outer_period_torque", "outer period (10 frames), torque input", None, None)):
        st = steps.get(mode, {}) if mode else {}
        instr = st.get(kind, {}).get("median") if st else None
        cells = []
        for n in (3, 7):
            name = f"executive/{key}/N={n}"
            cells += [fmt_ns(t(mb, name)), f"{fmt_ns(t(mb, name, kind='real'))} ({fmt_ns(t(mb, name, 'min', 'real'))})"]
            if n == 3:
                cells.append(fmt_int(instr))
        w(f"| {label} | " + " | ".join(cells) + " |")
    w("")
    w("**CANopen, one cycle** of the master (`CanopenMaster<N>`, CSV): `begin_cycle` (SYNC) + `poll` over the "
      "frames the nodes send after that SYNC counter (every TPDO1, the TPDO2 of the joint whose turn it is, one "
      "navigation frame on counters 1–5), pre-queued in an in-memory `CanPort` + `read` of the joints and the "
      "navigation sample + `write` (one RPDO1 per joint). The master is brought to Operational first by a scripted "
      "set of nodes (boot-up, SDO replies, the CiA 402 walk). Averaged over the 10 SYNC counters.")
    w("")
    w("| | N = 3 | N = 7 |")
    w("|---|---:|---:|")
    w(f"| CPU | {fmt_ns(t(mb, 'canopen/cycle/N=3'))} | {fmt_ns(t(mb, 'canopen/cycle/N=7'))} |")
    w(f"| wall (min) | {fmt_ns(t(mb, 'canopen/cycle/N=3', kind='real'))} ({fmt_ns(t(mb, 'canopen/cycle/N=3', 'min', 'real'))}) | "
      f"{fmt_ns(t(mb, 'canopen/cycle/N=7', kind='real'))} ({fmt_ns(t(mb, 'canopen/cycle/N=7', 'min', 'real'))}) |")
    w(f"| instructions | {fmt_int(ir('canopen/cycle/N=3'))} | {fmt_int(ir('canopen/cycle/N=7'))} |")
    w("")
    mbtxt = read(os.path.join(out, "microbench.txt"))
    canlines = [ln for ln in mbtxt.splitlines() if ln.startswith("canopen N=")]
    if canlines:
        w("As the benchmark's setup printed it:")
        w("")
        w("```")
        L.extend(canlines)
        w("```")
        w("")
        for ln in canlines:
            m = re.search(r"N=(\d+):.*; (\d+) of (\d+) joints healthy", ln)
            if m and int(m.group(2)) < int(m.group(3)):
                w(f"**Finding (N = {m.group(1)}):** only {m.group(2)} of {m.group(3)} joints report healthy "
                  "after the scripted cycle: the frames the benchmark queues do not match what the master expects "
                  "(`co::tpdo2_counter`, `CanopenMaster::begin_cycle`), so the cycle's cost above is not that of a "
                  "healthy bus.")
                w("")

    # ---- KDL ----
    w("## 2. Orocos KDL side by side (N = 7)")
    w("")
    w("The same 7-joint chain in both: the arm of `arm7_satellite.urdf` as a fixed-base chain from its base link, "
      "built from the same `RobotDescription` the firmware's `ModelParams<7>` come from (fixed links merged, so the "
      "link inertias are the ones of H_m); the project's model with the base at the identity and at rest. Before "
      "anything is timed, the benchmark checks on 16 random configurations (it exits if any is above 1e-9 relative "
      "to the largest entry):")
    w("")
    w("| check | max relative difference |")
    w("|---|---:|")
    for key, label in (("kdl_check_mass", "`JntToMass` vs H_m"), ("kdl_check_coriolis", "`JntToCoriolis` vs c_m at zero base twist (gravity 0)"),
                       ("kdl_check_fk", "`ChainFkSolverPos_recursive` vs p_E, R_E"), ("kdl_check_jacobian", "`ChainJntToJacSolver` vs J_m")):
        w(f"| {label} | {context.get(key, '–')} |")
    w("")
    w("Each pair starts from the joint state, and the project's side is the firmware's own functions, so it does at "
      "least KDL's work: for H_m `update_kinematics` + `update_body_inertias` + `update_composite_inertia` (the "
      "composite-rigid-body pass, which builds H_b and H_bm with H_m; the base elimination H_b⁻¹H_bm that "
      "`update_inertia` adds is no part of H_m and is timed apart below); for c_m `update_kinematics` + "
      "`update_body_inertias` + `update_bias` (also c_b and C*); for FK `update_kinematics` (also the CoM, origin "
      "and axis of every link); for J_m `update_kinematics` + `update_generalized_jacobian` (also J_b and J*).")
    w("")
    w("| computation | KDL CPU | freefloat CPU | **KDL / freefloat** (CPU) | wall ratio | KDL instr. | freefloat instr. | instr. ratio |")
    w("|---|---:|---:|---:|---:|---:|---:|---:|")
    for r in kdl_rows:
        w(f"| {r['label']} | {fmt_ns(r['k_cpu'])} | {fmt_ns(r['f_cpu'])} | "
          f"**{r['ratio']:.2f}×** | {r['ratio_w']:.2f}× | {fmt_int(r['k_ir'])} | {fmt_int(r['f_ir'])} | "
          f"{r['ratio_ir']:.2f}× |" if r["ratio"] and r["ratio_ir"] else f"| {r['label']} | – | – | – | – | – | – | – |")
    w("")
    misses = [r for r in kdl_rows if r["ratio"] is not None and r["ratio"] < KDL_GOAL]
    if misses:
        w("**Goal missed** (≥ 5×): " + "; ".join(f"{r['label'].split(':')[0]} by a factor {KDL_GOAL / r['ratio']:.1f}"
                                              for r in misses) + ". What bounds it, from callgrind (instructions per "
          "call, self cost per function of the project's side):")
        w("")
        for r in kdl_rows:
            p = pieces.get(f"vs_kdl/{r['key']}/freefloat")
            if not p:
                continue
            calls = p["calls"]
            w(f"<details><summary>{r['label']}: freefloat {p['per_call']:,.0f} instructions per call</summary>")
            w("")
            w("| self instructions per call | share | function |")
            w("|---:|---:|---|")
            for name, cost in p["profile"][:9]:
                if name.startswith("main") or "_M_invoke" in name:
                    continue
                w(f"| {cost / calls:,.0f} | {100.0 * cost / p['total']:.1f} % | `{name}` |")
            w("")
            w("</details>")
            w("")
        # What bounds each missed ratio, from the parts timed and counted alone (section 1's pieces).
        part = {k: (t(mb, f"model/{k}/N=7"), ir(f"model/{k}/N=7"))
                for k in ("fk", "sincos", "body_inertias", "composite_inertia", "base_elimination", "cstar")}
        if all(v[0] and v[1] for v in part.values()):
            def cost(*keys):
                return sum(part[k][0] for k in keys), sum(part[k][1] for k in keys)
            w("What each missed ratio is bounded by, from the parts of the project's side timed and counted alone "
              "(N = 7, same run; `model/…` rows of section 1):")
            w("")
            w("| computation | 5× allows (CPU) | the project's side, part by part (CPU, instructions) | what is left to cut |")
            w("|---|---:|---|---|")
            parts_of = {
                "mass": ("fk", "body_inertias", "composite_inertia"),
                "coriolis": ("fk", "body_inertias", "cstar"),
                "fk": ("fk",),
            }
            names = {"fk": "kinematics", "sincos": "of which the 7 sin/cos pairs", "body_inertias": "world-frame inertias R I Rᵀ",
                     "composite_inertia": "composite-rigid-body pass", "base_elimination": "base elimination",
                     "cstar": "Newton-Euler bias (+ C*)"}
            for r in kdl_rows:
                if r["key"] not in parts_of or r["ratio"] is None or r["ratio"] >= KDL_GOAL:
                    continue
                budget = r["k_cpu"] / KDL_GOAL
                keys = parts_of[r["key"]]
                desc = []
                for k in keys:
                    desc.append(f"{names[k]} {fmt_ns(part[k][0])} ({fmt_int(part[k][1])})")
                    if k == "fk":
                        desc.append(f"{names['sincos']} {fmt_ns(part['sincos'][0])} ({fmt_int(part['sincos'][1])})")
                total, _ = cost(*keys)
                floor_keys = ("sincos",) if r["key"] == "fk" else ("fk", "body_inertias")
                floor, _ = cost(*floor_keys)
                floor_what = ("the sin/cos pairs alone" if r["key"] == "fk"
                              else "the kinematics and the world-frame inertias alone (what every dynamics pass needs first)")
                verdict = (f"{floor_what} take {fmt_ns(floor)}, {100 * floor / budget:.0f} % of the budget: "
                           f"the rest would have to cost {fmt_ns(max(budget - floor, 0))}, against {fmt_ns(total - floor)} now")
                w(f"| {r['label']} | {fmt_ns(budget)} | " + "; ".join(desc) + f"; sum {fmt_ns(total)} | {verdict} |")
            w("")
            w("The parts are each timed alone with their inputs in cache, so their sum is close to, not equal to, the "
              "pair's own time. The sin/cos pairs are fdlibm's kernels inline (about 90 instructions a pair; the C "
              "library's `sincos` costs more); KDL's FK does 7 frame products on the tip frame alone, while the "
              "project's also gives every link's CoM, origin and axis, which J*, H* and C* need in the same cycle.")
            w("")

    # ---- instruction counts per step ----
    w("## 3. Instructions per step over the paper run (`freefloat-steps`, callgrind)")
    w("")
    w("`freefloat-steps record` runs the paper scenario (15 s: 15 000 frames, 1 500 outer steps) in one process on "
      "the direct port, executive and simulator in lockstep, and records every frame's measurement and command; "
      "`freefloat-steps replay` runs a fresh executive on those measurements under `valgrind --tool=callgrind "
      "--collect-atstart=no --instr-atstart=no`, with collection on only around `step()` and one dump per step, and checks that it "
      "sends the recorded commands bit for bit. The first step of each kind also pays one-time costs "
      "(shown apart); the statistics are over all the others.")
    w("")
    w("| input | step | steps | first step | min | median | max | spread | distinct counts |")
    w("|---|---|---:|---:|---:|---:|---:|---:|---:|")
    for m in ("torque", "velocity"):
        s = steps.get(m) or {}
        for kind in ("outer", "inner"):
            k = s.get(kind)
            if not k:
                continue
            w(f"| {m} | {kind} | {k['steps']:,} | {k['first_count']:,} (frame {k['first_frame']}) | {k['min']:,} | "
              f"{k['median']:,.0f} | {k['max']:,} | {100 * k['spread']:.2f} % | {k['distinct_count']} |")
    w("")
    w("By phase of the run (steps in each third; the path ends at t = 10 s of 15):")
    w("")
    w("| input | step | start min / median / max | middle | end |")
    w("|---|---|---|---|---|")
    for m in ("torque", "velocity"):
        s = steps.get(m) or {}
        for kind in ("outer", "inner"):
            k = s.get(kind)
            if not k:
                continue
            cells = [f"{p['min']:,} / {p['median']:,.0f} / {p['max']:,}" for p in k["by_phase"]]
            w(f"| {m} | {kind} | " + " | ".join(cells) + " |")
    w("")
    w("What the remaining differences are (self instructions of the dearest step minus the cheapest, per function; "
      "and of the first step minus the median one):")
    w("")
    for m in ("torque", "velocity"):
        s = steps.get(m) or {}
        for kind in ("outer", "inner"):
            k = s.get(kind)
            if not k:
                continue
            d = ", ".join(f"`{n}` {c:+,}" for n, c in k["diff_max_minus_min"][:5]) or "none"
            f = ", ".join(f"`{n}` {c:+,}" for n, c in k["first_minus_median"][:4]) or "none"
            w(f"- {m}, {kind}: max − min (frames {k['max_frame']} and {k['min_frame']}): {d}; first − median: {f}")
    w("")
    for m in ("torque", "velocity"):
        log = read(os.path.join(out, "callgrind", f"steps-{m}.log"))
        lines = [ln for ln in log.splitlines() if ln.startswith("replayed") or ln.strip().startswith("wall time")]
        if lines:
            w(f"- {m}: " + " ".join(x.strip() for x in lines[:1]) + ".")
            if len(lines) > 2:
                w(f"  Natively: {lines[2].strip()}")
    w("")
    prof = (steps.get("velocity") or {}).get("outer")
    if prof:
        w("<details><summary>Flat profile of the median outer step, velocity input</summary>")
        w("")
        w("| self instructions | function |")
        w("|---:|---|")
        for n, c in prof["profile_median"][:12]:
            w(f"| {c:,} | `{n}` |")
        w("")
        w("</details>")
        w("")

    # ---- simulation speed ----
    w("## 4. Simulation speed (`freefloat run`)")
    w("")
    w(f"The paper scenario (15 s simulated, RK4 at {physics_step_text()}, log.csv every 1 ms) in one process; the wall time is "
      "the CLI's own (`summary.json`: `wall_time_s`, `real_time_factor`).")
    w("")
    w("| port | input | best real-time factor | its wall time | all runs |")
    w("|---|---|---:|---:|---|")
    for tag in ("direct-torque", "direct-velocity", "virtual-torque", "virtual-velocity", "vcan0-torque"):
        if tag not in sim:
            continue
        bus, mode = tag.split("-")
        allr = ", ".join(f"{r:.1f}×" for r, _ in sim[tag])
        w(f"| {bus} | {mode} | **{best[tag][0]:.1f}×** | {best[tag][1]:.2f} s | {allr} |")
    uml = [(bus, mode) for mode in ("torque", "velocity") for bus in ("vcan", "virtual") if f"uml-{bus}-{mode}" in sim]
    for bus, mode in uml:
        tag = f"uml-{bus}-{mode}"
        label = ("vcan0 (two processes over SocketCAN, lockstep), inside user-mode Linux" if bus == "vcan"
                 else "virtual CAN bus, one process, inside the same user-mode Linux")
        w(f"| {label} | {mode} | **{best[tag][0]:.2f}×** | {best[tag][1]:.2f} s | one run (`paper_vcan_tests`) |")
    vc = read(os.path.join(out, "sim", "vcan0.txt")).strip()
    if vc and not uml:
        w(f"| vcan0 (two processes over SocketCAN, lockstep) | torque | not measured here: {vc} | | |")
    w("")
    if uml:
        w("This kernel has no CAN, so the vcan0 lockstep run is measured where CI runs it: inside Debian's user-mode "
          "Linux kernel (`tools/vcan/run_vcan_tests.sh`), whose every system call is a trap into a host process. "
          "The virtual-bus run in the same guest shows what the guest itself costs; the difference between the two "
          "rows is the SocketCAN round trips of the lockstep (two processes, a SYNC-to-RPDO exchange every 1 ms).")
        w("")
    in_process = ("direct-torque", "direct-velocity", "virtual-torque", "virtual-velocity", "vcan0-torque")
    if any(best[tag][0] < RTF_GOAL for tag in in_process if tag in best):
        w("**Goal missed** (≥ 100×). What bounds it: callgrind over the same scenario shortened to 1 s (1 000 frames), "
          "instructions of each call the run's loop makes:")
        w("")
        for bus in ("direct", "virtual"):
            r = runs.get(bus)
            if not r:
                continue
            w(f"| {bus} port: callee of the run loop | calls | instructions | share of the run |")
            w("|---|---:|---:|---:|")
            for name, n, c in r["callees"][:7]:
                w(f"| `{name}` | {n:,} | {c:,} | {100.0 * c / r['total']:.1f} % |")
            w(f"| (whole program) | | {r['total']:,} | 100 % |")
            w("")
        r = runs.get("direct")
        if r:
            per = {name: (c / n if n else 0, c) for name, n, c in r["callees"]}
            plant = next((v for k, v in per.items() if "Plant::advance" in k), None)
            log = next((v for k, v in per.items() if "RunLog::record" in k), None)
            step = next((v for k, v in per.items() if "Executive" in k and "step" in k), None)
            if plant and log and step:
                w(f"The firmware's share (`Executive::step`: {step[0]:,.0f} instructions per frame, "
                  f"{100.0 * step[1] / r['total']:.1f} % of the direct run) does not bound the factor: the simulator "
                  f"does (`Plant::advance`, the floating-base dynamics integrated by RK4 at {physics_step_text()}: {plant[0]:,.0f} "
                  f"instructions per 1 ms frame, {100.0 * plant[1] / r['total']:.0f} %), then the CSV log "
                  f"(`RunLog::record`, printf of every row: {log[0]:,.0f} per frame, {100.0 * log[1] / r['total']:.0f} %).")
                rv = runs.get("virtual")
                if rv and rv["callees"]:
                    name, n, c = rv["callees"][0]
                    w(f"On the virtual CAN bus the largest callee is `{name}` ({100.0 * c / rv['total']:.0f} % of that "
                      f"run: the CiA 402 drive emulators and the plant behind them), and the bus itself "
                      f"(`VirtualCanBus`) adds its arbitration and timing of every frame; the run costs "
                      f"{rv['total'] / r['total']:.2f}× the direct run's instructions.")
                w("")

    # ---- jitter ----
    w("## 5. Jitter: the firmware loop beside cyclictest (`freefloat-jitter`)")
    w("")
    if jit_md:
        w(f"`freefloat-jitter --duration {a.jitter_seconds} --out DIR` (its own table):")
        w("")
        L.extend(jit_md.rstrip("\n").splitlines())
        w("")
        if os.path.exists(os.path.join(out, "jitter", "jitter.png")):
            w("![wake-up latency histograms: firmware loop and cyclictest](figures/jitter.png)")
            w("")
        inl = load_json(os.path.join(out, "jitter-inline", "jitter.json"))
        if jit and inl:
            w("The same benchmark with the simulator's step inline on the real-time thread (`--plant inline`, "
              "the way it ran before the plant thread), run right after:")
            w("")
            w("| firmware loop | p50 | p99 | p99.9 | max (µs) | ratio p50 / p99 / p99.9 / max to cyclictest | "
              "own compute p50 / p99 / max (µs) | slips: own computation / latency | stale measurements |")
            w("|---|---:|---:|---:|---:|---|---|---|---:|")
            for name, j in (("plant on its own thread", jit), ("plant inline", inl)):
                f, r, oc = j["firmware"], j.get("ratio", {}), j.get("own_compute_us", j.get("compute_us", {}))
                w(f"| {name} | {f['p50_us']:.0f} | {f['p99_us']:.0f} | {f['p99_9_us']:.0f} | {f['max_us']:.0f} | "
                  + " / ".join(fmt_ratio(r.get(k)) for k in ("p50", "p99", "p99_9", "max")) + " | "
                  + f"{oc.get('p50', 0):.1f} / {oc.get('p99', 0):.1f} / {oc.get('max', 0):.1f} | "
                  + f"{j.get('slips_own_compute', j.get('overruns', 0))} / {j.get('slips_latency', 0)} | "
                  + f"{j.get('stale_measurements', 0)} |")
            w("")
    elif os.path.exists(os.path.join(out, "jitter.missing")):
        w("Not measured: `freefloat-jitter` is not built yet (it comes with the real-time runtime).")
        w("")
    else:
        w("Not measured: `freefloat-jitter` ran but wrote no table"
          + (f" ({read(os.path.join(out, 'jitter.failed')).strip()})" if os.path.exists(os.path.join(out, "jitter.failed")) else "") + ".")
        w("")

    # ---- stages ----
    w("## How long each stage took")
    w("")
    w("| stage | seconds |")
    w("|---|---:|")
    total = 0
    for line in read(os.path.join(out, "stages.tsv")).splitlines():
        name, ms = line.split("\t")
        total += int(ms)
        w(f"| {name} | {int(ms) / 1000:.1f} |")
    w(f"| (all before the report) | {total / 1000:.1f} |")
    w("")
    root = os.path.dirname(os.path.dirname(os.path.abspath(a.doc)))
    w("Notes: Debian's libbenchmark prints \"Library was built as DEBUG\": that is about the library's own "
      "build (its timing loop), not the code measured, which is built Release. Outputs of the run (the Google "
      f"Benchmark JSON, the kept callgrind dumps, the runs) are in `{os.path.relpath(os.path.abspath(out), root)}/`.")
    w("")

    with open(a.doc, "w") as f:
        f.write("\n".join(L))
    print(f"report: {len(L)} lines")


if __name__ == "__main__":
    main()
