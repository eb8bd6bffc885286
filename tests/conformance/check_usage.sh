#!/bin/sh
# check_usage.sh KIT PLUGIN_DIR: --check names are validated. A name that is neither a check nor
# a group is a usage error (exit 2) that lists the valid names; a valid name that applies to no
# component of the plugin is a usage error too; a group and an exact name still run.
kit="$1"; dir="$2"
err=$("$kit" "$dir/env_ok.so" --seed 1 --check env.nonsense 2>&1 >/dev/null)
rc=$?
echo "$err"
[ "$rc" -eq 2 ] || { echo "FAIL: --check env.nonsense: expected exit code 2, got $rc"; exit 1; }
echo "$err" | grep -q "no check or group named 'env.nonsense'" || { echo "FAIL: the error does not name the bad check"; exit 1; }
echo "$err" | grep -q "valid checks: .*env.values" || { echo "FAIL: the error does not list the valid checks"; exit 1; }
echo "$err" | grep -q "valid groups .*planner\." || { echo "FAIL: the error does not list the groups"; exit 1; }
err=$("$kit" "$dir/env_ok.so" --seed 1 --check env.spec --check nonsense.* 2>&1 >/dev/null)
rc=$?
[ "$rc" -eq 2 ] || { echo "FAIL: a bad group next to a good check: expected exit code 2, got $rc"; exit 1; }
echo "$err" | grep -q "'nonsense\.\*'" || { echo "FAIL: the error does not name the bad group"; exit 1; }
err=$("$kit" "$dir/env_ok.so" --seed 1 --check planner.gradient 2>&1 >/dev/null)
rc=$?
echo "$err"
[ "$rc" -eq 2 ] || { echo "FAIL: --check planner.gradient on an environment plugin: expected exit code 2, got $rc"; exit 1; }
echo "$err" | grep -q "none of the selected checks applies .*env.point_broken (env)" || { echo "FAIL: no 'applies to nothing' message"; exit 1; }
out=$("$kit" "$dir/env_ok.so" --seed 1 --check env. --check library.exports)
rc=$?
[ "$rc" -eq 0 ] || { echo "$out"; echo "FAIL: --check env. --check library.exports: exit code $rc"; exit 1; }
echo "$out" | grep -q "PASS .*env.values" || { echo "$out"; echo "FAIL: the env. group did not run env.values"; exit 1; }
echo "$out" | grep -q "PASS .*library.exports" || { echo "$out"; echo "FAIL: library.exports did not run"; exit 1; }
if echo "$out" | grep -q "library.abi"; then echo "$out"; echo "FAIL: an unselected check ran"; exit 1; fi
echo "ok: --check names are validated"
