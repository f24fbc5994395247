#!/usr/bin/env bash
# The campaign's Slurm engine gives the same results as the local engine: one campaign is planned
# twice with the same seed, run locally in one shard, and run on a private one-node Slurm cluster
# (tools/campaign/slurm_cluster.sh) as a 3-task array plus a dependent report job; the reports must
# be equal and the results equal up to row order.
#
#   slurm_campaign_test.sh FREEFLOAT_BINARY CAMPAIGN_YAML WORKDIR
#
# Steps (each one timed):
#   slurm_cluster.sh start WORKDIR/cluster                (stopped by a trap, whatever happens)
#   FREEFLOAT campaign plan CAMPAIGN_YAML --runs 12 --seed 7 --out WORKDIR/local   (and WORKDIR/slurm)
#     -> the two runs.csv are identical
#   FREEFLOAT campaign run WORKDIR/local --shard 0/1 --jobs 2
#   FREEFLOAT campaign report WORKDIR/local
#   FREEFLOAT campaign slurm WORKDIR/slurm --shards 3 --partition ff --submit
#     -> its output has a line naming both jobs, e.g. `submitted array job 12 and report job 13`:
#        the array job's id follows the words "array job", the report job's id follows "report job"
#        (ARRAY_ID_RE and REPORT_ID_RE below; change them there if the CLI words it otherwise)
#   wait until both jobs have left the queue (300 s; on timeout squeue, the daemons' logs and the
#   jobs' output are printed); a job that ends FAILED, CANCELLED, TIMEOUT... fails the test
#   WORKDIR/slurm/report.csv and report.md equal WORKDIR/local's (diff shown otherwise);
#   results.csv equal once sorted (header first, rows by column 1 numerically, then column 2)
#
# Exit: 0 pass; 1 a step failed; 2 usage; 77 (ctest SKIP) Slurm cannot be run here: the cluster
# script found a package missing or no root, reason on stderr. At exit the cluster is stopped and
# none of the daemons it started may still run.
set -uo pipefail

# The submit line's job ids; the first group of each is the id.
ARRAY_ID_RE='array job ([0-9]+)'
REPORT_ID_RE='report job ([0-9]+)'
WAIT_TIMEOUT=${FF_SLURM_TEST_TIMEOUT:-300}

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
CLUSTER=${FF_SLURM_CLUSTER_SCRIPT:-$here/../../tools/campaign/slurm_cluster.sh}

[ $# -eq 3 ] || { echo "usage: $0 FREEFLOAT_BINARY CAMPAIGN_YAML WORKDIR" >&2; exit 2; }
abs() { echo "$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"; }
FF=$(abs "$1")
YAML=$(abs "$2")
mkdir -p "$3"
WORK=$(cd "$3" && pwd)
[ -x "$FF" ] || { echo "FAIL: $FF is not an executable" >&2; exit 1; }
[ -f "$YAML" ] || { echo "FAIL: no campaign file $YAML" >&2; exit 1; }

fail() { echo "FAIL: $*" >&2; exit 1; }

step_name="" step_t0=""
step() {  # step NAME: ends the previous step (printing its time) and starts NAME
  local now=$EPOCHREALTIME
  [ -z "$step_name" ] || awk -v n="$step_name" -v a="$now" -v b="$step_t0" 'BEGIN { printf "[step] %-22s %7.2f s\n", n, a - b }'
  step_name=${1:-}
  step_t0=$now
}

run() {  # run COMMAND...: echoes and runs it; a nonzero exit fails the test with its output
  echo "+ $*"
  "$@" >"$WORK/last.out" 2>&1
  local rc=$?
  cat "$WORK/last.out"
  [ $rc -eq 0 ] || fail "exit $rc: $*"
}

# The cluster: stopped at exit whatever happened, then none of its daemons may be left.
started_pids=""
cleanup() {
  local rc=$? pid left=""
  trap - EXIT
  if [ -f "$WORK/cluster/pids" ]; then
    started_pids=$(awk '{ print $2 }' "$WORK/cluster/pids")
    step "cluster stop"
    "$CLUSTER" stop "$WORK/cluster" || { echo "FAIL: slurm_cluster.sh stop failed" >&2; rc=1; }
    step ""
    for pid in $started_pids; do
      # A zombie (State Z) has ended; only its parent's wait is missing.
      case $(sed -n 's/^State:[[:space:]]*//p' "/proc/$pid/status" 2>/dev/null) in
        "" | Z*) ;;
        *) left+=" $pid($(cat "/proc/$pid/comm" 2>/dev/null))" ;;
      esac
    done
    [ -z "$left" ] || { echo "FAIL: still running after stop:$left" >&2; rc=1; }
  fi
  case $rc in
    0) echo "PASS" ;;
    77) echo "SKIP" ;;
    *) echo "FAILED (exit $rc)" ;;
  esac
  exit $rc
}
trap cleanup EXIT

# A cluster left running in WORKDIR by an earlier, interrupted test is stopped before its files go.
[ ! -f "$WORK/cluster/pids" ] || "$CLUSTER" stop "$WORK/cluster" || fail "cannot stop the cluster in $WORK/cluster"
rm -rf "$WORK/local" "$WORK/slurm" "$WORK/cluster" "$WORK/last.out"

# The cluster first: a machine without Slurm skips at once, and it comes up while nothing else runs.
step "cluster start"
"$CLUSTER" start "$WORK/cluster" >"$WORK/cluster.env"
rc=$?
[ $rc -ne 77 ] || { echo "SKIP: the Slurm cluster cannot run here (above: why)" >&2; exit 77; }
[ $rc -eq 0 ] || fail "slurm_cluster.sh start exited $rc"
# shellcheck disable=SC1091  # `export SLURM_CONF=...`, written by the start above
. "$WORK/cluster.env"
echo "SLURM_CONF=$SLURM_CONF"

step "plan (twice)"
run "$FF" campaign plan "$YAML" --runs 12 --seed 7 --out "$WORK/local"
run "$FF" campaign plan "$YAML" --runs 12 --seed 7 --out "$WORK/slurm"
cmp "$WORK/local/runs.csv" "$WORK/slurm/runs.csv" ||
  { diff -u "$WORK/local/runs.csv" "$WORK/slurm/runs.csv" | head -n 40; fail "the two plans' runs.csv differ"; }

step "local run"
run "$FF" campaign run "$WORK/local" --shard 0/1 --jobs 2
step "local report"
run "$FF" campaign report "$WORK/local"

step "slurm submit"
run "$FF" campaign slurm "$WORK/slurm" --shards 3 --partition ff --submit
array_id="" report_id=""
while IFS= read -r line; do
  [[ "$line" =~ $ARRAY_ID_RE ]] && array_id=${BASH_REMATCH[1]}
  [[ "$line" =~ $REPORT_ID_RE ]] && report_id=${BASH_REMATCH[1]}
done <"$WORK/last.out"
if [ -z "$array_id" ] || [ -z "$report_id" ]; then
  fail "no job ids in the output above (expected a line like 'submitted array job ID and report job ID2')"
fi
echo "array job $array_id, report job $report_id"

dump_cluster() {  # what there is to see when the jobs did not end as they should
  echo "--- squeue:"; squeue -t all 2>&1
  local f
  for f in "$WORK/cluster/log/slurmctld.log" "$WORK/cluster/log/slurmd.log"; do
    echo "--- last lines of $f:"; tail -n 40 "$f" 2>&1
  done
  for job in "$array_id" "$report_id"; do
    echo "--- scontrol show job $job:"; scontrol show job "$job" 2>&1 | head -n 40
  done
  while IFS= read -r f; do
    echo "--- last lines of $f:"; tail -n 20 "$f"
  done < <(find "$WORK/slurm" -name '*.out' -o -name '*.err' 2>/dev/null | sort)
}

job_states() {  # job_states ID: the states of the job (or of each array task), "gone" if purged
  local out
  if out=$(squeue -h -t all -j "$1" -o %T 2>&1); then
    echo "$out"
  elif [[ "$out" == *"Invalid job id"* ]]; then
    echo gone
  else
    echo "squeue-error: $out"
  fi
}

step "slurm jobs"
t0=$SECONDS
final=""
while :; do
  busy=0 bad="" errors=""
  for job in "$array_id" "$report_id"; do
    while IFS= read -r s; do
      case $s in
        COMPLETED | gone) ;;
        PENDING | RUNNING | CONFIGURING | COMPLETING | SUSPENDED | REQUEUED | RESIZING) busy=1 ;;
        squeue-error:*) errors+="$s " ;;
        *) bad+="job $job: $s " ;;
      esac
    done < <(job_states "$job")
  done
  reason=$(squeue -h -j "$report_id" -o %r 2>/dev/null || true)
  [[ "$reason" != *DependencyNeverSatisfied* ]] || bad+="report job $report_id: DependencyNeverSatisfied "
  [ -z "$errors" ] || { dump_cluster; fail "squeue failed: $errors"; }
  [ -z "$bad" ] || { dump_cluster; fail "a job did not complete: $bad"; }
  if [ $busy -eq 0 ]; then
    final="array $(job_states "$array_id" | sort | uniq -c | tr -s ' \n' ' '); report $(job_states "$report_id" | tr '\n' ' ')"
    break
  fi
  [ $((SECONDS - t0)) -lt "$WAIT_TIMEOUT" ] || { dump_cluster; fail "jobs still queued after $WAIT_TIMEOUT s"; }
  sleep 1
done
echo "jobs ended: $final"

step "compare"
status=0
for f in report.csv report.md; do
  [ -f "$WORK/slurm/$f" ] || { echo "FAIL: the Slurm campaign wrote no $f" >&2; status=1; continue; }
  diff -u "$WORK/local/$f" "$WORK/slurm/$f" >"$WORK/$f.diff" ||
    { echo "FAIL: $f differs (local vs slurm):" >&2; head -n 60 "$WORK/$f.diff" >&2; status=1; }
done
sorted() {  # sorted RESULTS_CSV: the header, then the rows by column 1 (number) and column 2
  head -n 1 "$1"
  tail -n +2 "$1" | LC_ALL=C sort -t, -k1,1n -k2,2
}
if [ -f "$WORK/slurm/results.csv" ] && [ -f "$WORK/local/results.csv" ]; then
  sorted "$WORK/local/results.csv" >"$WORK/local.results.sorted.csv"
  sorted "$WORK/slurm/results.csv" >"$WORK/slurm.results.sorted.csv"
  diff -u "$WORK/local.results.sorted.csv" "$WORK/slurm.results.sorted.csv" >"$WORK/results.diff" ||
    { echo "FAIL: results.csv differ once sorted (local vs slurm):" >&2; head -n 60 "$WORK/results.diff" >&2
      status=1; }
else
  for f in "$WORK"/{local,slurm}/results.csv; do [ -f "$f" ] || echo "FAIL: no $f" >&2; done
  status=1
fi
[ $status -eq 0 ] || fail "the Slurm campaign's output differs from the local one's"
echo "report.csv, report.md and results.csv (sorted) are the same for both engines"
step ""
