#!/usr/bin/env python3
"""The report of a campaign directory (freefloat campaign report DIR).

Reads DIR/campaign.yaml (the requirements, the fault kinds), DIR/runs.csv (the draws) and
DIR/results.csv (a row per finished run and mode), and writes
  DIR/report.csv   a row per (run, mode): pass or fail, and every requirement it missed
  DIR/report.md    what a person reads first: pass/fail counts, the misses, percentiles, the
                   worst runs, the difference between the modes run by run, the fault kinds
  DIR/figures/     histograms of the figures of merit and scatter plots against each dispersed
                   parameter (matplotlib)
Nothing in report.md or report.csv depends on where or how the runs ran (machine, shards, order,
wall time), so the same campaign run locally and on a cluster gives the same files.

Requirements (campaign.yaml, `requirements:`), checked on every run:
  status ok                the run went to its end (not failed, crashed or timed out)
  max_position_error_m     max |e_P| over the motion   } only in runs without an injected fault:
  position_error_at_tf_m   |e_P| at t_f                } a fault stops the arm on purpose
  position_error_at_end_m  |e_P| at the end            }
  torque_within_limits     max_i |tau_i| / limit_i <= 1, where the drive bounds its torque: torque
                           input and the PI velocity drive (the ideal velocity drive's torque is
                           whatever the velocity step takes, and is not limited)
  velocity_within_limits   max_i |dq_i| / limit_i <= 1, in every run: a fault must not drive a joint
                           past its limit either
  final_mode               the mode the run ends in (a fault kind's final_mode replaces it)
  a fault kind's detect / within_ms: the fault is detected, within the bound from its start
"""
import csv
import math
import os
import sys

import yaml

MODES = ('torque', 'velocity')
SCATTER_POINTS = 1500  # per mode and plot


def read_csv(path):
    with open(path, newline='') as f:
        return list(csv.DictReader(f))


def num(v):
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def fmt(v, digits=4):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return '–'
    if v == 0:
        return '0'
    return f'{v:.{digits}g}'


def percentile(values, q):
    """Linear interpolation between closest ranks (numpy's default), on sorted finite values."""
    v = sorted(x for x in values if not math.isnan(x))
    if not v:
        return math.nan
    k = (len(v) - 1) * q / 100.0
    lo, hi = math.floor(k), math.ceil(k)
    return v[lo] + (v[hi] - v[lo]) * (k - lo)


def check(row, req):
    """The requirements the row misses (empty: it passes)."""
    miss = []
    if row['status'] != 'ok':
        return [f"status {row['status']}: {row['error']}".strip()]
    faulted = row['fault_kind'] != ''
    if not faulted:
        for key, col, label in (('max_position_error_m', 'max_position_error_m', 'max ‖e_P‖'),
                                ('position_error_at_tf_m', 'position_error_at_tf_m', '‖e_P‖ at t_f'),
                                ('position_error_at_end_m', 'position_error_at_end_m', '‖e_P‖ at the end')):
            if key in req and not num(row[col]) <= float(req[key]):
                miss.append(f'{label} {fmt(1e3 * num(row[col]))} mm > {fmt(1e3 * float(req[key]))} mm')
    bounded = row['drive'] != 'velocity-ideal'
    if req.get('torque_within_limits') and bounded and not num(row['max_torque_ratio']) <= 1.0:
        miss.append(f"torque {fmt(num(row['max_torque_ratio']))} x its limit")
    if req.get('velocity_within_limits') and not num(row['max_velocity_ratio']) <= 1.0:
        miss.append(f"joint velocity {fmt(num(row['max_velocity_ratio']))} x its limit")
    if row['expected_fault']:
        latency = num(row['expected_latency_ms'])
        if not latency >= 0:
            miss.append(f"{row['expected_fault']} not detected")
        elif row['within_ms'] and latency > num(row['within_ms']):
            miss.append(f"{row['expected_fault']} detected after {fmt(latency)} ms > {row['within_ms']} ms")
    if row['expected_final_mode'] and row['final_mode'] != row['expected_final_mode']:
        miss.append(f"ended {row['final_mode']}, not {row['expected_final_mode']}")
    return miss


def sort_key(row):
    mode = row['mode']
    return (int(row['index']), MODES.index(mode) if mode in MODES else len(MODES), mode)


def load(dir_):
    campaign = yaml.safe_load(open(os.path.join(dir_, 'campaign.yaml')))
    runs = {int(r['index']): r for r in read_csv(os.path.join(dir_, 'runs.csv'))}
    results = sorted(read_csv(os.path.join(dir_, 'results.csv')), key=sort_key)
    return campaign, runs, results


def mode_rows(results, mode):
    return [r for r in results if r['mode'] == mode]


METRICS = (('max_position_error_m', 'max ‖e_P‖ over the motion', 'mm', 1e3),
           ('position_error_at_tf_m', '‖e_P‖ at t_f', 'mm', 1e3),
           ('max_orientation_error_rad', 'max e_O', 'deg', 180 / math.pi),
           ('base_rotation_rad', 'base rotation at the end', 'deg', 180 / math.pi),
           ('max_torque_ratio', 'torque / its limit, max over joints', '', 1.0),
           ('max_velocity_ratio', 'joint velocity / its limit, max over joints', '', 1.0))


def percentile_table(results, modes):
    out = ['| figure | mode | runs | p50 | p90 | p99 | max | worst run |', '|---|---|---:|---:|---:|---:|---:|---:|']
    for col, label, unit, scale in METRICS:
        for mode in modes:
            rows = [r for r in mode_rows(results, mode) if r['status'] == 'ok']
            vals = [scale * num(r[col]) for r in rows]
            if not vals:
                continue
            worst = max(rows, key=lambda r: num(r[col]))
            cells = ' | '.join(fmt(percentile(vals, q)) for q in (50, 90, 99, 100))
            out.append(f"| {label}{' [' + unit + ']' if unit else ''} | {mode} | {len(vals)} | {cells} | {worst['index']} |")
    return out


def worst_runs(results, runs, modes, params, count=5):
    out = []
    for mode in modes:
        rows = sorted((r for r in mode_rows(results, mode) if r['status'] == 'ok'),
                      key=lambda r: (-num(r['max_position_error_m']), int(r['index'])))[:count]
        if not rows:
            continue
        out += [f'**{mode}**, by max ‖e_P‖:', '', '| run | max ‖e_P‖ [mm] | ‖e_P‖ at t_f [mm] | ' +
                ' | '.join(params) + ' |', '|---:|---:|---:|' + '---:|' * len(params)]
        for r in rows:
            draw = runs.get(int(r['index']), {})
            out.append(f"| {r['index']} | {fmt(1e3 * num(r['max_position_error_m']))} | "
                       f"{fmt(1e3 * num(r['position_error_at_tf_m']))} | " +
                       ' | '.join(fmt(num(draw.get(p))) if not math.isnan(num(draw.get(p))) else str(draw.get(p, ''))
                                  for p in params) + ' |')
        out.append('')
    return out


def mode_difference(results, modes):
    """Run by run, velocity input minus torque input."""
    if not ('torque' in modes and 'velocity' in modes):
        return [], None
    t = {r['index']: r for r in mode_rows(results, 'torque') if r['status'] == 'ok'}
    v = {r['index']: r for r in mode_rows(results, 'velocity') if r['status'] == 'ok'}
    both = sorted(set(t) & set(v), key=int)
    if not both:
        return [], None
    out = ['| difference (velocity − torque), run by run | runs | p1 | p50 | p99 | max abs | run of max abs |',
           '|---|---:|---:|---:|---:|---:|---:|']
    diffs = {}
    for col, label in (('max_position_error_m', 'max ‖e_P‖ [mm]'), ('position_error_at_tf_m', '‖e_P‖ at t_f [mm]')):
        d = [(1e3 * (num(v[i][col]) - num(t[i][col])), i) for i in both]
        vals = [x for x, _ in d]
        worst = max(d, key=lambda x: (abs(x[0]), -int(x[1])))
        out.append(f'| {label} | {len(d)} | {fmt(percentile(vals, 1))} | {fmt(percentile(vals, 50))} | '
                   f'{fmt(percentile(vals, 99))} | {fmt(abs(worst[0]))} | {worst[1]} |')
        diffs[col] = vals
    rel = [abs(num(v[i]['max_position_error_m']) - num(t[i]['max_position_error_m'])) /
           max(num(t[i]['max_position_error_m']), 1e-12) for i in both]
    out += ['', f'The relative difference of max ‖e_P‖ between the modes: median {fmt(100 * percentile(rel, 50))} %, '
            f'99th percentile {fmt(100 * percentile(rel, 99))} %, at most {fmt(100 * max(rel))} %.']
    return out, diffs


def fault_table(results, checks):
    kinds = sorted({r['fault_kind'] for r in results if r['fault_kind']})
    if not kinds:
        return []
    out = ['| fault kind | mode | runs | detected as | within bound | bound [ms] | latency p50 / max [ms] | '
           'final mode as required | misses (run) |', '|---|---|---:|---|---:|---:|---:|---:|---|']
    for k in kinds:
        for mode in MODES:
            rows = [r for r in results if r['fault_kind'] == k and r['mode'] == mode]
            if not rows:
                continue
            lat = [num(r['expected_latency_ms']) for r in rows if num(r['expected_latency_ms']) >= 0]
            within = sum(1 for r in rows if num(r['expected_latency_ms']) >= 0 and
                         (not r['within_ms'] or num(r['expected_latency_ms']) <= num(r['within_ms'])))
            mode_ok = sum(1 for r in rows if not r['expected_final_mode'] or r['final_mode'] == r['expected_final_mode'])
            misses = [r['index'] for r in rows if checks[(r['index'], r['mode'])]]
            out.append(f"| {k} | {mode} | {len(rows)} | {rows[0]['expected_fault'] or '–'} | {within} | "
                       f"{rows[0]['within_ms'] or '–'} | {fmt(percentile(lat, 50))} / {fmt(max(lat) if lat else math.nan)} | "
                       f"{mode_ok} | {', '.join(misses[:20]) + (' …' if len(misses) > 20 else '') or 'none'} |")
    return out


def figures(dir_, results, runs, modes, params, diffs):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig_dir = os.path.join(dir_, 'figures')
    os.makedirs(fig_dir, exist_ok=True)
    made = []
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for ax, (col, label) in zip(axes, (('max_position_error_m', 'max ‖e_P‖ over the motion [mm]'),
                                       ('position_error_at_tf_m', '‖e_P‖ at t_f [mm]'))):
        for mode in modes:
            vals = [1e3 * num(r[col]) for r in mode_rows(results, mode) if r['status'] == 'ok']
            if vals:
                ax.hist(vals, bins=50, alpha=0.6, label=f'{mode} input ({len(vals)} runs)')
        ax.set_xlabel(label)
        ax.set_ylabel('runs')
        ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(fig_dir, 'histograms.png'), dpi=110)
    plt.close(fig)
    made.append('histograms.png')
    numeric = [p for p in params if all(not math.isnan(num(r.get(p))) for r in runs.values())]
    numeric = [p for p in numeric if len({r[p] for r in runs.values()}) > 1]
    for col, label, name in (('max_position_error_m', 'max ‖e_P‖ [mm]', 'scatter.png'),
                             ('position_error_at_tf_m', '‖e_P‖ at t_f [mm]', 'scatter_tf.png')):
        if not numeric:
            break
        cols = min(3, len(numeric))
        rows_n = math.ceil(len(numeric) / cols)
        fig, axes = plt.subplots(rows_n, cols, figsize=(4.2 * cols, 3.4 * rows_n), squeeze=False)
        for ax, p in zip(axes.flat, numeric):
            for mode in modes:
                rs = [r for r in mode_rows(results, mode) if r['status'] == 'ok']
                rs = rs[::max(1, len(rs) // SCATTER_POINTS)]  # every k-th run: the plot, not the file, shows the cloud
                ax.scatter([num(runs[int(r['index'])][p]) for r in rs], [1e3 * num(r[col]) for r in rs],
                           s=3, alpha=0.4, label=mode)
            ax.set_xlabel(p)
            ax.set_ylabel(label)
        for ax in list(axes.flat)[len(numeric):]:
            ax.axis('off')
        axes.flat[0].legend(markerscale=4)
        fig.tight_layout()
        fig.savefig(os.path.join(fig_dir, name), dpi=80)
        plt.close(fig)
        made.append(name)
    kinds = sorted({r['fault_kind'] for r in results if r['fault_kind'] and r['expected_fault']})
    if kinds:
        fig, ax = plt.subplots(figsize=(8, 0.45 * len(kinds) + 1.5))
        for y, k in enumerate(kinds):
            rs = [r for r in results if r['fault_kind'] == k and num(r['expected_latency_ms']) >= 0]
            ax.scatter([num(r['expected_latency_ms']) for r in rs], [y] * len(rs), s=6, alpha=0.3)
            bound = num(rs[0]['within_ms']) if rs and rs[0]['within_ms'] else math.nan
            if not math.isnan(bound):
                ax.plot([bound, bound], [y - 0.35, y + 0.35], color='red')
        ax.set_yticks(range(len(kinds)), kinds)
        ax.set_xscale('symlog', linthresh=1.0)
        ax.set_xlim(left=0)
        ax.set_xlabel('detection latency from the fault\'s start [ms] (red: the bound)')
        fig.tight_layout()
        fig.savefig(os.path.join(fig_dir, 'detection.png'), dpi=110)
        plt.close(fig)
        made.append('detection.png')
    if diffs:
        fig, ax = plt.subplots(figsize=(6, 4))
        ax.hist(diffs['max_position_error_m'], bins=60)
        ax.set_xlabel('max ‖e_P‖, velocity input − torque input, run by run [mm]')
        ax.set_ylabel('runs')
        fig.tight_layout()
        fig.savefig(os.path.join(fig_dir, 'mode_difference.png'), dpi=110)
        plt.close(fig)
        made.append('mode_difference.png')
    return made


def main():
    if len(sys.argv) != 2:
        sys.exit('usage: report.py CAMPAIGN_DIR')
    dir_ = sys.argv[1]
    campaign, runs, results = load(dir_)
    req = campaign.get('requirements') or {}
    modes = [m for m in (campaign.get('modes') or []) if m in MODES] or sorted({r['mode'] for r in results})
    with open(os.path.join(dir_, 'runs.csv'), newline='') as f:
        params = next(csv.reader(f))[2:]
    checks = {(r['index'], r['mode']): check(r, req) for r in results}
    with open(os.path.join(dir_, 'report.csv'), 'w', newline='') as f:
        w = csv.writer(f, lineterminator='\n')
        w.writerow(['index', 'mode', 'pass', 'misses'])
        for r in results:
            miss = checks[(r['index'], r['mode'])]
            w.writerow([r['index'], r['mode'], 'pass' if not miss else 'fail', '; '.join(miss)])
    planned = len(runs) * len(modes)
    failed = [r for r in results if checks[(r['index'], r['mode'])]]
    md = [f"# Campaign {campaign.get('name', '')}", '',
          f"{len(runs)} runs × {len(modes)} mode(s) ({', '.join(modes)}) = {planned} planned; {len(results)} finished; "
          f"{len(results) - len(failed)} pass, {len(failed)} fail. Sampling: {campaign.get('sampling', 'random')}. "
          f"Dispersed: {', '.join(params) if params else 'nothing'}.", '']
    if len(results) < planned:
        md += [f'**Not complete:** {planned - len(results)} runs have no result yet (run the shards again to finish).', '']
    md += ['## Requirements', '']
    md += [f'- {k}: {v}' for k, v in req.items()] or ['- none stated']
    for mode in modes:
        rows = mode_rows(results, mode)
        bad = sum(1 for r in rows if checks[(r['index'], r['mode'])])
        md.append(f'- **{mode}**: {len(rows) - bad} of {len(rows)} pass')
    md += ['', '## Misses', '']
    md += [f"- run {r['index']} ({r['mode']}): {'; '.join(checks[(r['index'], r['mode'])])}" for r in failed[:100]] or ['none']
    if len(failed) > 100:
        md.append(f'- … and {len(failed) - 100} more (report.csv)')
    md += ['', '## Percentiles', ''] + percentile_table(results, modes)
    diff, diffs = mode_difference(results, modes)
    if diff:
        md += ['', '## Velocity input against torque input, run by run', ''] + diff
    ft = fault_table(results, checks)
    if ft:
        md += ['', '## Fault kinds', ''] + ft
    md += ['', '## Worst runs', '', 'Rerun one with its full log: `freefloat campaign rerun DIR INDEX --out X`.', '']
    md += worst_runs(results, runs, modes, params)
    made = figures(dir_, results, runs, modes, params, diffs) if results else []
    md += ['## Figures', ''] + [f'![{m}](figures/{m})' for m in made]
    with open(os.path.join(dir_, 'report.md'), 'w') as f:
        f.write('\n'.join(md) + '\n')
    print(f"report: {len(results) - len(failed)} of {len(results)} runs pass ({len(failed)} fail); "
          f"{os.path.join(dir_, 'report.md')}, report.csv, figures/")


if __name__ == '__main__':
    main()
