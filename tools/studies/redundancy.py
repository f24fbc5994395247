#!/usr/bin/env python3
"""The null-space terms of the 7-joint arm, with and without each: runs, table and figures.

usage: redundancy.py BUILD_DIR [--out DIR] [--figures DIR]

Writes a variant of each scenario per term into DIR/scenarios (the scenario as shipped with its
`gains.null_space` and `gains.task_rows` replaced, its file paths made absolute), runs each with
`freefloat run --bus direct` in both input modes (fault protection on, as always), and for the
reaction null space the coupling along the runs (`freefloat-coupling`). Prints a markdown table,
writes DIR/summary.json, and draws into --figures (default docs/figures):
  redundancy_base.png      the base's attitude change against time (6-D and position-only task)
  redundancy_rates.png     the joint rates against their limits on arm7_singular
  redundancy_tracking.png  the tracking error on arm7_reach and arm7_singular
Exit status 1 if a run or the coupling tool fails, 2 on bad arguments.
"""
import argparse
import json
import math
import os
import subprocess
import sys

import numpy as np
import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCENARIOS = os.path.join(ROOT, "sim", "scenarios")
DAMPING = [20.0] * 7

PROJECTED = {"form": "projected", "damping": DAMPING, "singular_eigenvalue": 0.01}
REACTION = dict(PROJECTED, reaction={"attitude_gain": 5.0})
JOINT_10 = {"form": "joint_damping", "damping": [10.0] * 7}
JOINT_20 = {"form": "joint_damping", "damping": DAMPING}

# (scenario, variant name, gains.null_space or None for no term). The scenario's own task rows.
VARIANTS = [
    ("arm7_singular", "none", None),
    ("arm7_singular", "joint_damping_10", JOINT_10),
    ("arm7_singular", "joint_damping_20", JOINT_20),
    ("arm7_singular", "projected", PROJECTED),
    ("arm7_reach", "none", None),
    ("arm7_reach", "joint_damping_10", JOINT_10),
    ("arm7_reach", "projected", PROJECTED),
    ("arm7_reach", "reaction", REACTION),
    ("arm7_reach_position", "none", None),
    ("arm7_reach_position", "projected", PROJECTED),
    ("arm7_reach_position", "reaction", REACTION),
]
MODES = ("torque", "velocity")


def variant_file(out, scenario, name, null_space):
    with open(os.path.join(SCENARIOS, scenario + ".yaml")) as f:
        doc = yaml.safe_load(f)
    for key in ("robot", "bus"):
        if key in doc:
            doc[key] = os.path.normpath(os.path.join(SCENARIOS, doc[key]))
    doc["name"] = f"{scenario}-{name}"
    doc["gains"].pop("null_space", None)
    if null_space is not None:
        doc["gains"]["null_space"] = null_space
    path = os.path.join(out, "scenarios", f"{scenario}-{name}.yaml")
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        f.write("# Written by tools/studies/redundancy.py from sim/scenarios/%s.yaml\n" % scenario)
        yaml.safe_dump(doc, f, sort_keys=False)
    return path


def base_angle_deg(log):
    """The angle of the base's attitude change since t = 0, per row: 2 atan2(|v|, |w|) of q0⁻¹ q
    (an arccos of w would lose the small angles: the log prints w = 1 below some 1e-5 rad)."""
    q = np.stack([log["base_qw"], log["base_qx"], log["base_qy"], log["base_qz"]], 1)
    w0, v0 = q[0, 0], q[0, 1:]
    w = w0 * q[:, 0] + q[:, 1:] @ v0
    v = w0 * q[:, 1:] - q[:, :1] * v0 - np.cross(v0, q[:, 1:])
    return np.degrees(2.0 * np.arctan2(np.linalg.norm(v, axis=1), np.abs(w)))


def load_json(path):
    with open(path) as f:
        return json.load(f)


def figures_of_run(log, summary, limits):
    dq = np.stack([log["dq%d" % i] for i in range(1, 8)], 1)
    ratio = np.abs(dq) / limits
    t = log["t"]
    on_path = t <= summary["path_duration_s"]
    angle = base_angle_deg(log)
    fp = summary["fault_protection"]
    return {
        "final_mode": fp["final_mode"],
        "max_rate_over_limit": float(ratio.max()),
        "worst_joint": int(ratio.max(0).argmax()) + 1,
        "frames_over_limit": int((ratio.max(1) > 1.0).sum()),
        "commands_clamped": int(fp["commands_clamped"]),
        "max_eP_on_path_mm": float(1e3 * log["eP_norm"][on_path].max()),
        "eP_at_tf_mm": 1e3 * summary["position_error_at_tf_m"],
        "eP_at_end_mm": 1e3 * summary["position_error_at_end_m"],
        "max_eO_deg": summary["max_orientation_error_deg"],
        "base_rotation_end_deg": float(angle[-1]),
        "base_rotation_max_deg": float(angle.max()),
    }


def uncancellable_deg(coupling_csv):
    """The rotation no null-space motion can remove: the integral of ω_0's part outside range(A)."""
    c = np.genfromtxt(coupling_csv, delimiter=",", names=True)
    o = np.stack([c["outside_x"], c["outside_y"], c["outside_z"]], 1)
    dt = float(np.median(np.diff(c["t"])))
    return {
        "rank_a": sorted(set(int(r) for r in c["rank_a"])),
        "sigma_a": [float(c["sigma_a_%d" % i].min()) for i in (1, 2, 3)],
        "sigma_a_max": [float(c["sigma_a_%d" % i].max()) for i in (1, 2, 3)],
        "sigma_jw_min": float(c["sigma_jw_3"].min()),
        "sigma_jw_max": float(c["sigma_jw_1"].max()),
        "uncancellable_end_deg": float(np.degrees(np.linalg.norm(o.sum(0) * dt))),
        "uncancellable_max_deg": float(np.degrees(np.linalg.norm(np.cumsum(o, 0) * dt, axis=1).max())),
    }


def run_all(build, out):
    freefloat = os.path.join(build, "tools", "freefloat", "freefloat")
    coupling = os.path.join(build, "tools", "studies", "freefloat-coupling")
    for exe in (freefloat, coupling):
        if not os.access(exe, os.X_OK):
            sys.exit(f"redundancy.py: {exe}: not built (build the project in {build} first)")
    results, logs = {}, {}
    for scenario, name, null_space in VARIANTS:
        path = variant_file(out, scenario, name, null_space)
        for mode in MODES:
            key = f"{scenario}/{name}/{mode}"
            run_dir = os.path.join(out, "runs", scenario, name, mode)
            p = subprocess.run([freefloat, "run", path, "--mode", mode, "--bus", "direct", "--out", run_dir, "--force"],
                               capture_output=True, text=True)
            if p.returncode not in (0, 3):  # 3: ended in protection, which the table reports
                sys.stderr.write(p.stdout + p.stderr)
                sys.exit(f"redundancy.py: {key}: freefloat run failed (exit {p.returncode})")
            summary = load_json(os.path.join(run_dir, "summary.json"))
            log = np.genfromtxt(os.path.join(run_dir, "log.csv"), delimiter=",", names=True)
            limits = np.array(scenario_limits(path))
            results[key] = figures_of_run(log, summary, limits)
            logs[key] = log
            if scenario != "arm7_singular" and name in ("none", "reaction"):
                csv = os.path.join(run_dir, "coupling.csv")
                p = subprocess.run([coupling, path, os.path.join(run_dir, "log.csv"), "--out", csv],
                                   capture_output=True, text=True)
                if p.returncode != 0:
                    sys.stderr.write(p.stdout + p.stderr)
                    sys.exit(f"redundancy.py: {key}: freefloat-coupling failed (exit {p.returncode})")
                results[key]["coupling"] = uncancellable_deg(csv)
    return results, logs


def scenario_limits(path):
    """The URDF's joint velocity limits, in joint order (the drives' and the fault protection's)."""
    import xml.etree.ElementTree as ET
    with open(path) as f:
        doc = yaml.safe_load(f)
    root = ET.parse(os.path.join(os.path.dirname(path), doc["robot"])).getroot()
    return [float(j.find("limit").get("velocity")) for j in root.findall("joint") if j.get("type") == "revolute"]


def table(results):
    rows = ["| scenario | term | input | final mode | max ‖q̇_i‖/limit (joint) | frames over | max ‖e_P‖ on the path | ‖e_P‖ at t_f | max e_O | base rotation end / max |",
            "|---|---|---|---|---:|---:|---:|---:|---:|---:|"]
    for key, r in results.items():
        scenario, name, mode = key.split("/")
        rows.append(f"| {scenario} | {name} | {mode} | {r['final_mode']} | {r['max_rate_over_limit']:.3f} ({r['worst_joint']}) | "
                    f"{r['frames_over_limit']} | {r['max_eP_on_path_mm']:.2f} mm | {r['eP_at_tf_mm']:.2f} mm | {r['max_eO_deg']:.2f}° | "
                    f"{r['base_rotation_end_deg']:.4f}° / {r['base_rotation_max_deg']:.4f}° |")
    lines = ["", "Coupling A = J_ω N* along the runs (rank, σ range, the rotation outside its range):"]
    for key, r in results.items():
        if "coupling" in r:
            c = r["coupling"]
            lines.append(f"- {key}: rank {c['rank_a']}, σ(A) {c['sigma_a'][0]:.4g}..{c['sigma_a_max'][0]:.4g} / "
                         f"{c['sigma_a_max'][1]:.2g} / {c['sigma_a_max'][2]:.2g}, σ(J_ω) {c['sigma_jw_min']:.3g}..{c['sigma_jw_max']:.3g}; "
                         f"outside the range: {c['uncancellable_end_deg']:.4f}° at the end, {c['uncancellable_max_deg']:.4f}° at most")
    return "\n".join(rows + lines)


def draw(logs, results, figures):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    os.makedirs(figures, exist_ok=True)
    styles = {"none": ("k", "no term"), "joint_damping_10": ("tab:orange", "joint damping k = 10"),
              "joint_damping_20": ("tab:red", "joint damping k = 20"), "projected": ("tab:blue", "projected k = 20"),
              "reaction": ("tab:green", "projected + reaction null space")}

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.2))
    for ax, scenario, title in ((axes[0], "arm7_reach", "arm7_reach (6-D task)"),
                                (axes[1], "arm7_reach_position", "arm7_reach_position (position-only task)")):
        for name in ("none", "projected", "reaction"):
            key = f"{scenario}/{name}/torque"
            a = base_angle_deg(logs[key])
            ax.semilogy(logs[key]["t"], np.maximum(a, 1e-6), color=styles[name][0], label=styles[name][1])
        ax.axhline(0.01, color="grey", ls=":", label="0.01°")
        ax.set_title(title)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("base attitude change [deg]")
        ax.set_ylim(1e-5, 10)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(figures, "redundancy_base.png"), dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(8, 4.2))
    for name in ("none", "joint_damping_10", "projected"):
        for mode, ls in (("torque", "-"), ("velocity", "--")):
            key = f"arm7_singular/{name}/{mode}"
            log = logs[key]
            dq = np.stack([log["dq%d" % i] for i in range(1, 8)], 1)
            lim = np.array(scenario_limits_cached())
            ax.plot(log["t"], (np.abs(dq) / lim).max(1), ls, color=styles[name][0],
                    label=f"{styles[name][1]}, {mode} ({results[key]['final_mode']})")
    ax.axhline(1.0, color="grey", ls=":")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("max over joints of |q̇_i| / limit_i")
    ax.set_title("arm7_singular: joint rates against their limits (fault protection on)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(figures, "redundancy_rates.png"), dpi=110)
    plt.close(fig)

    fig, axes = plt.subplots(2, 2, figsize=(12, 7), sharex="col")
    for col, scenario, names in ((0, "arm7_reach", ("none", "joint_damping_10", "projected", "reaction")),
                                 (1, "arm7_singular", ("none", "joint_damping_10", "projected"))):
        for name in names:
            key = f"{scenario}/{name}/torque"
            log = logs[key]
            axes[0][col].plot(log["t"], 1e3 * log["eP_norm"], color=styles[name][0], label=styles[name][1])
            axes[1][col].plot(log["t"], np.degrees(log["eO_norm"]), color=styles[name][0], label=styles[name][1])
        axes[0][col].set_title(f"{scenario}, torque input")
        axes[0][col].set_ylabel("‖e_P‖ [mm]")
        axes[1][col].set_ylabel("e_O [deg]")
        axes[1][col].set_xlabel("t [s]")
        for r in (0, 1):
            axes[r][col].grid(True, alpha=0.3)
            axes[r][col].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(figures, "redundancy_tracking.png"), dpi=110)
    plt.close(fig)


_LIMITS = []


def scenario_limits_cached():
    if not _LIMITS:
        _LIMITS.extend(scenario_limits(os.path.join(SCENARIOS, "arm7_singular.yaml")))
    return _LIMITS


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("build")
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "redundancy"))
    ap.add_argument("--figures", default=os.path.join(ROOT, "docs", "figures"))
    a = ap.parse_args()
    results, logs = run_all(a.build, a.out)
    with open(os.path.join(a.out, "summary.json"), "w") as f:
        json.dump(results, f, indent=1)
    print(table(results))
    draw(logs, results, a.figures)
    print(f"\nwrote {a.out}/summary.json and {a.figures}/redundancy_{{base,rates,tracking}}.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
