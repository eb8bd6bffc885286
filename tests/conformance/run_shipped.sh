#!/bin/sh
# run_shipped.sh KIT PLUGIN_DIR OUT_DIR SEED...: run the kit over every plugin in PLUGIN_DIR (as
# found when the test runs, so plugins added later are covered) once per SEED, JUnit reports into
# OUT_DIR/seed<S>/. SEED "random" draws a fresh seed, printed first so a failure can be replayed
# (the kit also prints a replay line for every failing randomised check).
# Small step budgets keep the slower physics environments quick.
kit="$1"; dir="$2"; out="$3"; shift 3
[ "$#" -gt 0 ] || { echo "usage: run_shipped.sh KIT PLUGIN_DIR OUT_DIR SEED..."; exit 2; }
seeds=""
for s in "$@"; do
  if [ "$s" = "random" ]; then
    s=$(od -An -N4 -tu4 /dev/urandom | tr -d ' \n')
    echo "random seed for this run: $s (replay: $0 $kit $dir $out $s)"
  fi
  seeds="$seeds $s"
done
status=0; found=0
for seed in $seeds; do
  mkdir -p "$out/seed$seed"
  found=0
  for f in "$dir"/*.so; do
    [ -e "$f" ] || continue
    found=$((found + 1))
    name=$(basename "$f" .so)
    if "$kit" "$f" --seed "$seed" --max-steps 150 --timeout 120 --junit "$out/seed$seed/$name.xml"; then
      echo "ok: $name conforms (seed $seed)"
    else
      echo "FAIL: $name does not conform (seed $seed)"
      status=1
    fi
  done
  # Capabilities a config switches on: the Fetch initiation sets.
  for engine in bullet ode; do
    f="$dir/hilorl_fetch_$engine.so"
    [ -e "$f" ] || continue
    if "$kit" "$f" --component "env.fetch_$engine" --config '{"initiation_sets": true, "chained_skill_starts": true}' \
         --seed "$seed" --max-steps 150 --timeout 120 --junit "$out/seed$seed/hilorl_fetch_${engine}_initiation.xml"; then
      echo "ok: env.fetch_$engine with initiation sets conforms (seed $seed)"
    else
      echo "FAIL: env.fetch_$engine with initiation sets does not conform (seed $seed)"
      status=1
    fi
  done
done
[ "$found" -gt 0 ] || { echo "FAIL: no plugins in $dir"; exit 1; }
echo "$found plugin(s) checked with seed(s)$seeds"
exit $status
