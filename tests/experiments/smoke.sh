#!/bin/sh
# Every experiment in docs/experiments, run the way docs/results.md runs it but with tiny budgets,
# so that the configs and commands cannot rot. Usage: smoke.sh HILORL EXPERIMENTS_DIR WORK_DIR
set -eu
hilorl=$1 exp=$2 work=$3
rm -rf "$work"
mkdir -p "$work"
tiny="--set pretrain.steps=100 --set pretrain.eval_every=100 --set pretrain.eval_episodes=1
      --set planner_training.epochs=1 --set planner_training.episodes=2 --set joint.epochs=1
      --set joint.episodes=1 --set eval.episodes=2 --set flat.steps=100 --set flat.eval_every=100"
train() {  # name, then hilorl train arguments
  name=$1
  shift
  # shellcheck disable=SC2086
  "$hilorl" train "$@" $tiny --seed 0 --out "$work/$name" > "$work/$name.log" 2>&1 || {
    cat "$work/$name.log"
    echo "smoke: '$name' failed: hilorl train $*" >&2
    exit 1
  }
  test -s "$work/$name/eval.json"
}
# Table 1: HiLoRL, HiLoRL*, the flat baseline
train highway --config "$exp/highway.json"
train highway_star --config "$exp/highway.json" --no-joint
train highway_flat --config "$exp/highway.json" --flat
# An option alone (docs/results.md's "accelerate alone")
"$hilorl" eval --run "$work/highway" --option accelerate --episodes 2 --json > "$work/alone.json"
grep -q '"accelerate": 1.0' "$work/alone.json"
# Table 2: the MLP planner
train highway_mlp --config "$exp/highway_mlp.json"
# The hand-written planner over the same skills (what the options can do under a known rule)
train highway_rules --config "$exp/highway_rules.json" --pool "$work/highway" --no-joint
# Fig. 2: the overtake automaton, over the highway skills
train overtake --config "$exp/highway_overtake.json" --pool "$work/highway"
"$hilorl" automaton --run "$work/overtake" --traces 5 --replay 2 > "$work/overtake_automaton.log" 2>&1
test -s "$work/overtake/automaton/automaton.json"
# Tables 3 and 4: three Fetch tasks, both engines, with and without the expert pack
for task in pick_place pick_place_corner pick_lift_place; do
  train "fetch_$task" --config "$exp/fetch_$task.json"
  train "fetch_${task}_ode" --config "$exp/fetch_$task.json" --env env.fetch_ode
  train "fetch_${task}_expert" --config "$exp/fetch_${task}_expert.json"
done
# The options' ceiling: the planner over the scripted controller's phases, and its decisions
for task in pick_place pick_place_corner pick_lift_place; do
  train "fetch_${task}_scripted_options" --config "$exp/fetch_${task}_scripted_options.json"
done
"$hilorl" eval --run "$work/fetch_pick_place_scripted_options" --episodes 2 \
  --trace "$work/scripted_options_trace.json" > "$work/scripted_options_eval.log" 2>&1
grep -q '"decisions"' "$work/scripted_options_trace.json"
# The shaped planner reward (a documented deviation from the paper's sparse one)
train fetch_pick_place_progress --config "$exp/fetch_pick_place_progress.json"
# Table 5: the smaller cube, options fine-tuned under the frozen planner
train fetch_small_cube --from "$work/fetch_pick_place" --config "$exp/fetch_small_cube.json"
test -s "$work/fetch_small_cube/eval_before.json"
# Multi-seed comparisons: two seeds at once, then again (the finished runs are only evaluated)
for pass in 1 2; do
  # shellcheck disable=SC2086
  "$hilorl" sweep --config "$exp/highway.json" $tiny --seeds 0-1 --jobs 2 --out "$work/sweep" \
    > "$work/sweep.$pass.log" 2>&1 || { cat "$work/sweep.$pass.log"; echo "smoke: sweep failed" >&2; exit 1; }
  test -s "$work/sweep/sweep.json" && test -s "$work/sweep/s1/eval.json"
  cp "$work/sweep/sweep.json" "$work/sweep.$pass.json"
done
cmp "$work/sweep.1.json" "$work/sweep.2.json" && grep -q "(over 2 seeds" "$work/sweep.2.log"
echo "smoke: every experiment ran"
