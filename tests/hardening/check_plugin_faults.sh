#!/bin/sh
# A fault inside a plugin call, from the command line: the report names the component and the
# call, and the exit status is not 0.
# usage: check_plugin_faults.sh HILORL FAULTY_SO NO_ENTRY_SO WORKDIR
set -u
hilorl="$1" faulty="$2" no_entry="$3" work="$4"
rm -rf "$work" && mkdir -p "$work"
fail=0
# expect NAME STATUS FRAGMENT -- ARGS...: run, compare the exit status and look for FRAGMENT in stderr.
expect() {
  name="$1" want="$2" fragment="$3"
  shift 4
  "$@" >"$work/$name.out" 2>"$work/$name.err"
  rc=$?
  if [ "$rc" != "$want" ]; then
    echo "FAIL $name: exit status $rc, expected $want"; cat "$work/$name.err"; fail=1
  elif ! grep -qF -- "$fragment" "$work/$name.err"; then
    echo "FAIL $name: stderr lacks: $fragment"; cat "$work/$name.err"; fail=1
  else
    echo "ok   $name: $(grep -F -- "$fragment" "$work/$name.err" | head -1)"
  fi
}

expect segv 139 "hilorl: fatal signal SIGSEGV (invalid memory access) in plugin component 'env.faulty', call step (episode seed" -- \
  sh -c "'$hilorl' --plugin '$faulty' rollout --env env.faulty --episodes 2 --env-config '{\"fault\": \"segv\"}'"
expect abort 134 "hilorl: fatal signal SIGABRT (abort) in plugin component 'env.faulty', call step" -- \
  sh -c "'$hilorl' --plugin '$faulty' rollout --env env.faulty --episodes 2 --env-config '{\"fault\": \"abort\"}'"
expect hang 124 "hilorl: watchdog: no progress for 1 s in plugin component 'env.faulty', call step (episode seed" -- \
  "$hilorl" --plugin "$faulty" --call-timeout 1 rollout --env env.faulty --episodes 2 --env-config '{"fault": "hang"}'
expect bad_observation_in_training 1 \
  "env.faulty: step returned observation[0 (x)] = 1.5, outside its bounds [0, 1] (episode seed" -- \
  "$hilorl" --plugin "$faulty" train --env env.faulty --out "$work/run" --set 'predicates=[{"id": "predicates.faulty", "config": {}}]' \
  --set env.config.fault=oob_obs
expect bad_predicate_in_training 1 "predicates.faulty: evaluate returned predicate 0 (x>0.5) = 1.5, outside [0, 1]" -- \
  "$hilorl" --plugin "$faulty" train --env env.faulty --out "$work/run2" --set pretrain.steps=100 --set pretrain.eval_every=50 \
  --set 'predicates=[{"id": "predicates.faulty", "config": {"fault": "above_one"}}]'
# A non-plugin .so and a missing folder on the search path: skipped with a warning, the rest loads.
mkdir -p "$work/plugins" && cp "$no_entry" "$work/plugins/"
expect skipped_on_search_path 0 "skipped $work/plugins/test_no_entry.so: not a hilorl plugin" -- \
  env HILORL_PLUGIN_PATH="$work/plugins:$work/missing" "$hilorl" plugins
expect missing_folder_on_search_path 0 "skipped $work/missing: named in HILORL_PLUGIN_PATH but does not exist" -- \
  env HILORL_PLUGIN_PATH="$work/plugins:$work/missing" "$hilorl" plugins
expect explicit_bad_plugin 1 "not a hilorl plugin" -- "$hilorl" --plugin "$no_entry" plugins
exit $fail
