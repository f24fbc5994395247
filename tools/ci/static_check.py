#!/usr/bin/env python3
"""clang-tidy over firmware/, hal/ and tools/realtime/ (tools/ci/static.sh runs it).

Reads BUILD/compile_commands.json, keeps the translation units under firmware/, hal/ and
tools/realtime/ (the real-time runtime's instrumentation and plant link), writes them to
OUT/compile_commands.json (cppcheck reads the same file), runs clang-tidy on them in parallel with
the checked-in .clang-tidy, and collects every diagnostic once (a header's findings come from every
unit that includes it).

Clean means zero findings. The one exception is the baseline (--known): findings in
firmware/executive/ and firmware/canopen/, which are being rewritten, listed as
"path|check|message" lines (no line numbers, so that edits elsewhere in the file do not invalidate
them). They are printed as known and do not fail the run; a baseline entry that no longer occurs is
printed as fixed (remove it). A baseline entry for any other path is refused.

Exit status: 0 clean (apart from known findings), 1 new findings, 2 bad input or a tool failure.
"""
import argparse
import collections
import concurrent.futures
import json
import os
import re
import subprocess
import sys
import time

SCOPE = ("firmware/", "hal/", "tools/realtime/")
BASELINE_SCOPE = ("firmware/executive/", "firmware/canopen/")
DIAG = re.compile(r"^(?P<file>/[^:]+):(?P<line>\d+):(?P<col>\d+): (?:warning|error): (?P<msg>.*?) \[(?P<check>[^\]]+)\]$")


def fail(text):
    print(f"static_check: error: {text}", file=sys.stderr)
    sys.exit(2)


def load_units(build, root):
    path = os.path.join(build, "compile_commands.json")
    if not os.path.isfile(path):
        fail(f"{path} not found (configure with CMAKE_EXPORT_COMPILE_COMMANDS=ON first)")
    with open(path) as f:
        entries = json.load(f)
    prefixes = tuple(os.path.join(root, s) for s in SCOPE)
    units = [e for e in entries if os.path.abspath(e["file"]).startswith(prefixes)]
    if not units:
        fail(f"{path} has no translation unit under {', '.join(SCOPE)}")
    return units


def load_baseline(path):
    known = collections.Counter()
    if not path:
        return known
    if not os.path.isfile(path):
        fail(f"baseline {path} not found")
    with open(path) as f:
        for n, raw in enumerate(f, 1):
            line = raw.rstrip("\n")
            if not line.strip() or line.startswith("#"):
                continue
            parts = line.split("|", 2)
            if len(parts) != 3:
                fail(f"{path}:{n}: expected 'path|check|message', got {line!r}")
            if not parts[0].startswith(BASELINE_SCOPE):
                fail(f"{path}:{n}: {parts[0]} is not under {' or '.join(BASELINE_SCOPE)}: "
                     "only those folders may have known findings")
            known[tuple(parts)] += 1
    return known


def tidy(clang_tidy, db_dir, unit):
    start = time.monotonic()
    proc = subprocess.run([clang_tidy, "-p", db_dir, "--quiet", unit], capture_output=True, text=True)
    return unit, proc.returncode, proc.stdout + proc.stderr, time.monotonic() - start


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--root", required=True, help="source tree (holds .clang-tidy)")
    ap.add_argument("--build", required=True, help="configured build dir with compile_commands.json")
    ap.add_argument("--out", required=True, help="where to write the filtered compile_commands.json and the log")
    ap.add_argument("--known", help="baseline of known findings (executive/canopen only)")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    ap.add_argument("--clang-tidy", default="clang-tidy-14")
    args = ap.parse_args()

    root = os.path.abspath(args.root) + os.sep
    if not os.path.isfile(os.path.join(root, ".clang-tidy")):
        fail(f"{root}.clang-tidy not found")
    units = load_units(args.build, root)
    known = load_baseline(args.known)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "compile_commands.json"), "w") as f:
        json.dump(units, f, indent=1)

    findings = collections.OrderedDict()  # (rel, line, col, check, msg) -> None, in first-seen order
    per_unit = []
    log_path = os.path.join(args.out, "clang-tidy.log")
    files = sorted({os.path.abspath(u["file"]) for u in units})
    with open(log_path, "w") as log, concurrent.futures.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        for unit, rc, text, secs in pool.map(lambda u: tidy(args.clang_tidy, args.out, u), files):
            rel_unit = unit[len(root):]
            log.write(f"==== {rel_unit} (exit {rc}, {secs:.1f} s)\n{text}\n")
            per_unit.append((rel_unit, secs))
            n_before = len(findings)
            for line in text.splitlines():
                m = DIAG.match(line)
                if not m:
                    continue
                path = os.path.abspath(m["file"])
                if not path.startswith(root):
                    continue  # a system header slipped past the header filter
                rel = path[len(root):]
                check = re.sub(r",-warnings-as-errors$", "", m["check"])
                findings.setdefault((rel, int(m["line"]), int(m["col"]), check, m["msg"]), None)
            if rc != 0 and len(findings) == n_before:
                print(text, file=sys.stderr)
                fail(f"clang-tidy failed on {rel_unit} (exit {rc}) without a diagnostic; see {log_path}")
            print(f"  clang-tidy {rel_unit:45s} {secs:6.1f} s", flush=True)

    remaining = collections.Counter(known)
    new, old = [], []
    for key in findings:
        rel, line, col, check, msg = key
        k = (rel, check, msg)
        if remaining[k] > 0:
            remaining[k] -= 1
            old.append(key)
        else:
            new.append(key)
    fixed = [k for k, n in remaining.items() for _ in range(n)]

    def show(title, items):
        if items:
            print(title)
            for rel, line, col, check, msg in items:
                print(f"  {rel}:{line}:{col}: {msg} [{check}]")

    show(f"clang-tidy: {len(old)} known finding(s) in {' and '.join(BASELINE_SCOPE)} "
         "(docs/notes/static-findings-executive-canopen.md), not failing:", old)
    if fixed:
        print(f"clang-tidy: {len(fixed)} baseline entr(y/ies) no longer found: remove from {args.known}:")
        for rel, check, msg in fixed:
            print(f"  {rel}|{check}|{msg}")
    show(f"clang-tidy: {len(new)} NEW finding(s):", new)
    total = sum(s for _, s in per_unit)
    print(f"clang-tidy: {len(files)} translation units, {total:.0f} s of clang-tidy time over {args.jobs} job(s); "
          f"{len(new)} new, {len(old)} known; log {log_path}")
    return 1 if new else 0


if __name__ == "__main__":
    sys.exit(main())
