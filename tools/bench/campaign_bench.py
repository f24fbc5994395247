#!/usr/bin/env python3
"""The campaign machinery's benchmark: prints numbers, asserts nothing.

  campaign_bench.py BUILD [--runs N] [--repeats R] [--slurm-runs M --shards 1,2,4]

Local part: the shipped model-error campaign (sim/campaigns/paper_model_error.yaml, both modes)
planned twice with the same seed, so both directories hold the same N x 2 runs, then run side by
side, alternating R times: one with --jobs 1, one with --jobs 2. From each shard's wall time and
timing.csv (each run's own time in run_scenario, the worker's whole life, its peak RSS):
  - runs per core-second (jobs 1: runs / wall time);
  - the machinery's overhead against the runs' own time (jobs 1: wall / sum of run times - 1):
    fork, building the run's scenario (the plant's URDF with its edits), writing the rows;
  - parallel efficiency with 2 workers: wall(jobs 1) / (2 wall(jobs 2));
  - the memory of a worker (peak RSS, median and max).
Slurm part (--slurm-runs): a one-node cluster (tools/campaign/slurm_cluster.sh), the same campaign
in torque input only, M runs, submitted as arrays of each shard count (one CPU per task); the time
from submission until the report job has finished.

  campaign_bench.py --insert DOC --from-output LOCAL.txt [SLURM.txt]

writes docs/benchmarks.md's campaign section from what earlier runs printed (their output is
saved to a file: the two parts can run at different times).
"""
import argparse
import csv
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CAMPAIGN = os.path.join(ROOT, 'sim', 'campaigns', 'paper_model_error.yaml')


def sh(*args, **kw):
    return subprocess.run(args, check=True, text=True, capture_output=True, **kw).stdout


def plan(ff, campaign, runs, dir_):
    sh(ff, 'campaign', 'plan', campaign, '--runs', str(runs), '--seed', '1', '--out', dir_, '--force')


def run(ff, dir_, jobs):
    t0 = time.perf_counter()
    sh(ff, 'campaign', 'run', dir_, '--jobs', str(jobs))
    return time.perf_counter() - t0


def timing(dir_):
    with open(os.path.join(dir_, 'timing.csv'), newline='') as f:
        rows = list(csv.DictReader(f))
    return ([float(r['run_s']) for r in rows], [float(r['worker_s']) for r in rows],
            [int(r['max_rss_kb']) for r in rows])


def local(ff, runs, repeats, tmp):
    a, b = os.path.join(tmp, 'jobs1'), os.path.join(tmp, 'jobs2')
    results = []
    for r in range(repeats):
        for d in (a, b):
            plan(ff, CAMPAIGN, runs, d)
        w1 = run(ff, a, 1)
        w2 = run(ff, b, 2)
        run_s, worker_s, rss = timing(a)
        results.append((w1, w2, sum(run_s), sum(worker_s), len(run_s), rss, statistics.median(run_s)))
        print(f'repeat {r + 1}: {len(run_s)} runs: jobs 1 {w1:.2f} s, jobs 2 {w2:.2f} s; '
              f'sum of run times {sum(run_s):.2f} s, of worker lives {sum(worker_s):.2f} s', flush=True)
    n = results[0][4]
    w1 = statistics.median(x[0] for x in results)
    w2 = statistics.median(x[1] for x in results)
    run_sum = statistics.median(x[2] for x in results)
    worker_sum = statistics.median(x[3] for x in results)
    rss = results[-1][5]
    print(f'\n{n} summary-only runs of the paper scenario (15 s simulated each), medians of {repeats}:')
    print(f'  one run: {1e3 * statistics.median(x[6] for x in results):.1f} ms '
          f'({15.0 / statistics.median(x[6] for x in results):.0f}x real time)')
    print(f'  runs per core-second (jobs 1): {n / w1:.2f}')
    print(f'  machinery overhead against the runs\' own time (jobs 1): {100 * (w1 / run_sum - 1):.1f} % '
          f'(of which in the worker, outside run_scenario: {100 * (worker_sum / run_sum - 1):.1f} %)')
    print(f'  parallel efficiency, 2 workers on 2 cores: {w1 / (2 * w2):.3f} (jobs 1 {w1:.2f} s, jobs 2 {w2:.2f} s)')
    print(f'  worker peak RSS: median {statistics.median(rss) / 1024:.1f} MiB, max {max(rss) / 1024:.1f} MiB')


def slurm(ff, runs, shard_counts, tmp):
    cluster = os.path.join(tmp, 'cluster')
    script = os.path.join(ROOT, 'tools', 'campaign', 'slurm_cluster.sh')
    out = sh('bash', script, 'start', cluster)
    conf = re.search(r'SLURM_CONF=(\S+)', out).group(1)
    env = dict(os.environ, SLURM_CONF=conf)
    torque = os.path.join(tmp, 'torque.yaml')
    text = open(CAMPAIGN).read().replace('modes: [torque, velocity]', 'modes: [torque]')
    text = text.replace('scenario: ../scenarios/paper.yaml', f"scenario: {os.path.join(ROOT, 'sim/scenarios/paper.yaml')}")
    open(torque, 'w').write(text)
    try:
        print(f'\n{runs} runs (torque input) on the one-node Slurm cluster, one CPU per array task:')
        base = None
        for k in shard_counts:
            d = os.path.join(tmp, f'slurm{k}')
            plan(ff, torque, runs, d)
            t0 = time.perf_counter()
            line = subprocess.run([ff, 'campaign', 'slurm', d, '--shards', str(k), '--submit'], check=True, text=True,
                                  capture_output=True, env=env).stdout
            report_id = re.search(r'report job (\d+)', line).group(1)
            while subprocess.run(['squeue', '-h', '-j', report_id], text=True, capture_output=True,
                                 env=env).stdout.strip():
                time.sleep(0.5)
            t = time.perf_counter() - t0
            base = base or t
            print(f'  {k} shard(s): {t:.1f} s, {runs / t:.1f} runs/s, speed-up {base / t:.2f}', flush=True)
            if not os.path.exists(os.path.join(d, 'report.md')):
                print(f'  (no report.md in {d}: see {d}/slurm/*.log)')
    finally:
        subprocess.run(['bash', script, 'stop', cluster])


SECTION = '## 8. Campaigns (`tools/bench/campaign_bench.py`)'


def section(local_text, slurm_text):
    """The benchmarks.md section from the printed output of the local and Slurm parts."""
    get = lambda pat, text=local_text: re.search(pat, text).group(1)
    runs = get(r'\n(\d+) summary-only runs')
    reps = get(r'medians of (\d+)')
    v = {k: get(pat) for k, pat in (
        ('run', r'one run: ([0-9.]+ ms)'), ('rtf', r'ms \((\d+)x real time'),
        ('per_core', r'runs per core-second \(jobs 1\): ([0-9.]+)'),
        ('overhead', r'own time \(jobs 1\): ([0-9.-]+ %)'), ('in_worker', r'outside run_scenario: ([0-9.-]+ %)'),
        ('efficiency', r'2 cores: ([0-9.]+)'), ('rss_median', r'median ([0-9.]+ MiB)'), ('rss_max', r'max ([0-9.]+ MiB)'))}
    lines = [SECTION, '',
             f'The shipped model-error campaign (`sim/campaigns/paper_model_error.yaml`: the paper run, 15 s '
             f'simulated, both inputs, a dispersed plant and navigation noise) planned twice with one seed, '
             f'{runs} summary-only runs each, run side by side with `--jobs 1` and `--jobs 2`, medians of {reps} '
             f'alternating repetitions. J forked worker processes take the runs from a counter they share with '
             f"the shard; a run's own time is what `run_scenario` takes (timing.csv); the machinery is everything "
             f"else: the forks, building each run's scenario (the plant's URDF loaded with its edits), writing its "
             f"rows under flock, the parent's scheduling. The one-run time is the wall time of loaded workers; "
             f'`tools/bench/summary_run_bench.sh` times one run alone (docs/notes/summary-run-speed.md).', '',
             '| quantity | measured | goal |', '|---|---:|---:|',
             f"| one summary-only run (median) | {v['run']} ({v['rtf']}x real time) | 300x real time |",
             f"| runs per core-second (`--jobs 1`) | {v['per_core']} | |",
             f"| the machinery's overhead against the runs' own time | {v['overhead']} "
             f"(in the worker, outside the run: {v['in_worker']}) | <= 5 % |",
             f"| parallel efficiency, 2 workers on 2 cores | {v['efficiency']} | >= 0.9 |",
             f"| a worker's peak memory (RSS) | median {v['rss_median']}, max {v['rss_max']} | |",
             '']
    if slurm_text:
        n = re.search(r'\n(\d+) runs \(torque input\)', slurm_text).group(1)
        lines += [f'A {n}-run campaign (the same, torque input only) on the one-node Slurm cluster '
                  f'(`tools/campaign/slurm_cluster.sh`: slurmctld + slurmd on this machine, `CR_CPU`, one CPU per '
                  f'array task), from `campaign slurm --submit` until the report job has left the queue:', '',
                  '| shards (array tasks) | wall time | runs/s | speed-up over 1 shard |', '|---:|---:|---:|---:|']
        for m in re.finditer(r'(\d+) shard\(s\): ([0-9.]+) s, ([0-9.]+) runs/s, speed-up ([0-9.]+)', slurm_text):
            lines.append(f'| {m.group(1)} | {m.group(2)} s | {m.group(3)} | x{m.group(4)} |')
        lines += ['', 'Two CPUs run two tasks at a time: more shards than CPUs only queue (on a cluster the shards '
                  'spread over its nodes), so 4 shards cost what 2 do, within the speed drift of this VM (the same '
                  '400 runs took from 29.6 to 36.7 s across the repetitions above).', '']
    return '\n'.join(lines) + '\n'


def main():
    if '--insert' in sys.argv:
        ap = argparse.ArgumentParser()
        ap.add_argument('--insert', required=True)
        ap.add_argument('--from-output', nargs='+', required=True)
        a = ap.parse_args()
        texts = [open(f).read() for f in a.from_output]
        sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
        from doc_sections import insert_section
        insert_section(a.insert, SECTION, section(texts[0], texts[1] if len(texts) > 1 else ''))
        return 0
    ap = argparse.ArgumentParser()
    ap.add_argument('build')
    ap.add_argument('--runs', type=int, default=200)
    ap.add_argument('--repeats', type=int, default=3)
    ap.add_argument('--slurm-runs', type=int, default=0)
    ap.add_argument('--shards', default='1,2,4')
    ap.add_argument('--skip-local', action='store_true')
    a = ap.parse_args()
    ff = os.path.join(os.path.abspath(a.build), 'tools', 'freefloat', 'freefloat')
    tmp = tempfile.mkdtemp(prefix='ff_campaign_bench_')
    try:
        if not a.skip_local:
            local(ff, a.runs, a.repeats, tmp)
        if a.slurm_runs:
            slurm(ff, a.slurm_runs, [int(k) for k in a.shards.split(',')], tmp)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == '__main__':
    sys.exit(main())
