#!/usr/bin/env python3
"""The coverage threshold of tools/ci/coverage.sh.

Reads a gcovr --json-summary file (gcovr 5.x), prints the line and branch coverage of every file
and the totals, and exits 1 if the total line coverage is below --min-lines (percent). Also exits 1
if --min-file-lines is given and a file is below it, and 2 on a missing or malformed summary.
Every file in the summary counts: coverage.sh filters on the firmware/ folder, so a new folder
there is held to the same threshold.
"""
import argparse
import json
import sys


def fail(text):
    print(f"coverage_check: error: {text}", file=sys.stderr)
    sys.exit(2)


def pct(covered, total):
    return 100.0 * covered / total if total else 100.0


def cell(covered, total):
    return f"{covered:5d}/{total:<5d}{pct(covered, total):5.1f}%" if total else f"{'-':>16s}"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("summary", help="gcovr --json-summary output")
    ap.add_argument("--min-lines", type=float, required=True, help="minimum total line coverage, percent")
    ap.add_argument("--min-file-lines", type=float, default=None, help="optional minimum per file, percent")
    args = ap.parse_args()
    if not 0.0 <= args.min_lines <= 100.0:
        fail(f"--min-lines {args.min_lines} is not a percentage in [0, 100]")
    try:
        with open(args.summary) as f:
            data = json.load(f)
    except OSError as e:
        fail(f"cannot read {args.summary}: {e.strerror}")
    except json.JSONDecodeError as e:
        fail(f"{args.summary} is not JSON: {e}")
    files = data.get("files")
    if not isinstance(files, list):
        fail(f"{args.summary} has no 'files' list (is it gcovr --json-summary output?)")
    if not files:
        fail(f"{args.summary} lists no file: no coverage data was found (did the tests run?)")

    lines_total = lines_covered = branches_total = branches_covered = 0
    below = []
    print(f"{'file':52s} {'lines':>15s} {'branches':>15s}")
    for entry in sorted(files, key=lambda e: e.get("filename", "")):
        try:
            name = entry["filename"]
            lt, lc = int(entry["line_total"]), int(entry["line_covered"])
            bt, bc = int(entry["branch_total"]), int(entry["branch_covered"])
        except (KeyError, TypeError, ValueError):
            fail(f"{args.summary}: malformed file entry {entry!r}")
        lines_total += lt
        lines_covered += lc
        branches_total += bt
        branches_covered += bc
        print(f"{name:52s} {cell(lc, lt)} {cell(bc, bt)}")
        if args.min_file_lines is not None and pct(lc, lt) < args.min_file_lines:
            below.append((name, pct(lc, lt)))

    line_pct = pct(lines_covered, lines_total)
    branch_pct = pct(branches_covered, branches_total)
    print(f"{'TOTAL':52s} {cell(lines_covered, lines_total)} {cell(branches_covered, branches_total)}")
    print(f"coverage: lines {line_pct:.2f} % ({lines_covered} of {lines_total}), "
          f"branches {branch_pct:.2f} % ({branches_covered} of {branches_total}); "
          f"threshold: lines >= {args.min_lines:g} %")
    status = 0
    if line_pct < args.min_lines:
        print(f"coverage: FAILED: line coverage {line_pct:.2f} % is below {args.min_lines:g} %", file=sys.stderr)
        status = 1
    for name, p in below:
        print(f"coverage: FAILED: {name} has {p:.1f} % of its lines covered, below {args.min_file_lines:g} %",
              file=sys.stderr)
        status = 1
    return status


if __name__ == "__main__":
    sys.exit(main())
