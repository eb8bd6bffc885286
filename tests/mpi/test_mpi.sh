#!/bin/sh
# test_mpi.sh CASE HILORL MPIRUN DIR: one case of hilorl under mpirun (tests/mpi/CMakeLists.txt).
# The ranks oversubscribe this machine's cores (3 ranks on 2 cores): --oversubscribe.
set -eu
case_name=$1 hilorl=$2 mpirun=$3 dir=$4
rm -rf "$dir"
mkdir -p "$dir"
cd "$dir"
# mpirun refuses to start as root without these (CI runs as root).
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
# No network interfaces are probed beyond this machine's, and no warnings about them.
export OMPI_MCA_btl=self,vader OMPI_MCA_btl_vader_single_copy_mechanism=none
mpi() { np=$1; shift; "$mpirun" --oversubscribe -np "$np" "$hilorl" "$@"; }
fail() { echo "FAIL: $*" >&2; exit 1; }
# eval.json without its timing (seconds, steps per second), which differs from run to run.
numbers() { grep -v -e '"seconds"' -e '"steps_per_second"' "$1/eval.json"; }
same_run() {  # same_run A B: the same metrics CSV byte for byte and the same evaluation
  cmp "$1/metrics.csv" "$2/metrics.csv" || fail "$2/metrics.csv differs from $1/metrics.csv"
  numbers "$1" > "$1.numbers"
  numbers "$2" > "$2.numbers"
  cmp "$1.numbers" "$2.numbers" || fail "$2/eval.json's numbers differ from $1's"
}

# Small runs: every stage, validation (model selection) and the evaluation.
waypoints="--env env.waypoints --set pretrain.steps=1000 --set pretrain.eval_every=500 --set planner_training.episodes=6
  --set joint.epochs=3 --set joint.episodes=4 --set joint.select.episodes=10 --set eval.episodes=10"
highway="--env env.highway --set pretrain.steps=300 --set pretrain.eval_every=300 --set pretrain.restarts=2
  --set pretrain.eval_episodes=5 --set pretrain.restart_episodes=5
  --set planner_training.epochs=2 --set planner_training.episodes=5 --set joint.epochs=2 --set joint.episodes=2
  --set joint.select.restarts=1 --set joint.select.every=1 --set joint.select.episodes=7 --set eval.episodes=11"

case $case_name in
waypoints | highway)
  if [ "$case_name" = waypoints ]; then set -- $waypoints --set planner_training.epochs=4; else set -- $highway; fi
  "$hilorl" train "$@" --out one > one.log 2>&1 || { cat one.log; fail "1 process"; }
  for np in 2 3; do
    mpi $np train "$@" --out ranks$np > ranks$np.log 2>&1 || { cat ranks$np.log; fail "$np ranks"; }
    same_run one ranks$np
    # Only rank 0 prints the evaluation.
    [ "$(grep -c '^evaluation:' ranks$np.log)" = 1 ] || fail "$np ranks: not one evaluation printed"
  done
  [ -s one/metrics.csv ] && grep -q '^joint,' one/metrics.csv || fail "the run has no joint rows"
  ;;
sweep)
  # 4 seeds, the runs handed out by rank 0 to 2 ranks: the sweep of --jobs 1.
  set -- $waypoints --set planner_training.epochs=2 --seeds 0-3
  "$hilorl" sweep "$@" --jobs 1 --out jobs > jobs.log 2>&1 || { cat jobs.log; fail "--jobs 1"; }
  mpi 2 sweep "$@" --out ranks > ranks.log 2>&1 || { cat ranks.log; fail "2 ranks"; }
  cmp jobs/sweep.json ranks/sweep.json || fail "sweep.json differs"
  for s in 0 1 2 3; do same_run jobs/s$s ranks/s$s; done
  grep -q 'seed 3 done' ranks.log || fail "no progress line for seed 3"
  # What cannot run under mpirun says so.
  if mpi 2 sweep "$@" --jobs 2 --out bad > bad.log 2>&1; then fail "--jobs 2 under mpirun ran"; fi
  grep -q 'under mpirun each rank trains one run at a time' bad.log || { cat bad.log; fail "no --jobs message"; }
  if mpi 2 eval --run jobs/s0 > eval.log 2>&1; then fail "eval under mpirun ran"; fi
  grep -q 'hilorl eval runs in one process, not under mpirun with 2 ranks' eval.log || { cat eval.log; fail "no eval message"; }
  ;;
killed_rank)
  # A rank killed in the planner stage ends the job with a message naming it; the checkpoint
  # (written by rank 0 alone, atomically) resumes on 3 ranks to the run of 1, bit for bit.
  set -- $waypoints --set planner_training.epochs=40
  "$hilorl" train "$@" --out one > one.log 2>&1 || { cat one.log; fail "1 process"; }
  mpi 2 train "$@" --out cut > cut.log 2>&1 &
  job=$!
  i=0
  until grep -q '^planner,' cut/metrics.csv 2>/dev/null; do
    i=$((i + 1))
    [ $i -lt 600 ] || fail "no planner epoch within 60 s"
    sleep 0.1
  done
  killed=
  for e in /proc/[0-9]*/environ; do
    p=${e#/proc/}
    p=${p%/environ}
    tr '\0' '\n' < "$e" 2>/dev/null | grep -qx 'OMPI_COMM_WORLD_RANK=1' || continue
    tr '\0' ' ' < /proc/$p/cmdline 2>/dev/null | grep -q -- '--out cut ' || continue
    kill -9 "$p" && killed=$p
  done
  [ -n "$killed" ] || fail "no rank 1 to kill"
  if wait $job; then fail "the job went on without rank 1"; fi
  grep -q 'rank 1.*exited on signal 9' cut.log || { cat cut.log; fail "the message does not name rank 1"; }
  rows=$(wc -l < cut/metrics.csv)
  [ "$rows" -lt "$(wc -l < one/metrics.csv)" ] || fail "the run was not cut short"
  mpi 3 train "$@" --out cut --resume > resume.log 2>&1 || { cat resume.log; fail "resume on 3 ranks"; }
  same_run one cut
  ;;
shards)
  # Slurm job arrays: each shard runs its slice; --summarise merges them into the sweep.json
  # of the whole sweep; a bad --shard or a missing shard is an error that says so.
  set -- $waypoints --set planner_training.epochs=2 --seeds 0-2
  "$hilorl" sweep "$@" --out whole > whole.log 2>&1 || { cat whole.log; fail "the whole sweep"; }
  "$hilorl" sweep "$@" --shard 2/2 --out parts > part2.log 2>&1 || { cat part2.log; fail "shard 2/2"; }
  if "$hilorl" sweep --summarise parts > missing.log 2>&1; then fail "summarised without shard 1"; fi
  grep -q 'shard 1 of 2 is missing' missing.log || { cat missing.log; fail "no missing-shard message"; }
  "$hilorl" sweep "$@" --shard 1/2 --out parts > part1.log 2>&1 || { cat part1.log; fail "shard 1/2"; }
  [ ! -e parts/sweep.json ] || fail "a shard wrote sweep.json"
  "$hilorl" sweep --summarise parts > summary.log 2>&1 || { cat summary.log; fail "--summarise"; }
  cmp whole/sweep.json parts/sweep.json || fail "the merged sweep.json differs from the whole sweep's"
  for s in 0 1 2; do same_run whole/s$s parts/s$s; done
  if "$hilorl" sweep "$@" --shard 3/2 --out bad > bad.log 2>&1; then fail "--shard 3/2 ran"; fi
  grep -q "shard '3/2': K is 3, outside 1 to 2" bad.log || { cat bad.log; fail "no --shard message"; }
  ;;
*) fail "unknown case $case_name" ;;
esac
echo "ok: $case_name"
