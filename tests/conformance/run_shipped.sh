#!/bin/sh
# run_shipped.sh KIT PLUGIN_DIR OUT_DIR: run the kit over every plugin in PLUGIN_DIR (as found
# when the test runs, so plugins added later are covered), JUnit reports into OUT_DIR.
# Small step budgets keep the slower physics environments quick.
kit="$1"; dir="$2"; out="$3"
mkdir -p "$out"
status=0; found=0
for f in "$dir"/*.so; do
  [ -e "$f" ] || continue
  found=$((found + 1))
  name=$(basename "$f" .so)
  if "$kit" "$f" --seed 1 --max-steps 150 --timeout 120 --junit "$out/$name.xml"; then
    echo "ok: $name conforms"
  else
    echo "FAIL: $name does not conform"
    status=1
  fi
done
# Capabilities a config switches on: the Fetch initiation sets.
for engine in bullet ode; do
  f="$dir/hilorl_fetch_$engine.so"
  [ -e "$f" ] || continue
  if "$kit" "$f" --component "env.fetch_$engine" --config '{"initiation_sets": true, "chained_skill_starts": true}' \
       --seed 1 --max-steps 150 --timeout 120 --junit "$out/hilorl_fetch_${engine}_initiation.xml"; then
    echo "ok: env.fetch_$engine with initiation sets conforms"
  else
    echo "FAIL: env.fetch_$engine with initiation sets does not conform"
    status=1
  fi
done
[ "$found" -gt 0 ] || { echo "FAIL: no plugins in $dir"; exit 1; }
echo "$found plugin(s) checked"
exit $status
