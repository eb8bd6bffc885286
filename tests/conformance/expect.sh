#!/bin/sh
# expect.sh KIT PLUGIN CHECK STATUS [--reason TEXT]... [kit args...]
# Runs the kit with --json (fixed seed) and asserts that CHECK was reported with STATUS (its reason
# containing every fixed string TEXT given), that the kit survived to print its summary, and
# that its exit code is non-zero for fail / crash / timeout.
# CHECK "-" with STATUS "pass" asserts a clean run: exit code 0 and no fail / crash / timeout.
kit="$1"; plugin="$2"; check="$3"; status="$4"; shift 4
reasons=""
while [ "$1" = "--reason" ]; do reasons="$reasons$2
"; shift 2; done
out=$("$kit" "$plugin" --json --seed 1 "$@")
rc=$?
echo "$out"
echo "exit code: $rc"
echo "$out" | grep -q '"summary"' || { echo "FAIL: the kit did not finish its report"; exit 1; }
if [ "$check" = "-" ]; then
  [ "$rc" -eq 0 ] || { echo "FAIL: expected a clean run (exit 0)"; exit 1; }
  if echo "$out" | grep -Eq '"status":"(fail|crash|timeout)"'; then echo "FAIL: a check failed"; exit 1; fi
  echo "ok: clean run"
  exit 0
fi
[ "$rc" -ne 0 ] || { echo "FAIL: expected a non-zero exit code"; exit 1; }
echo "$out" | grep -Eq "\"check\":\"$check\".*\"status\":\"$status\"" ||
  { echo "FAIL: expected $check to be reported as $status"; exit 1; }
line=$(echo "$out" | grep -E "\"check\":\"$check\".*\"status\":\"$status\"")
while IFS= read -r reason; do
  [ -n "$reason" ] || continue
  echo "$line" | grep -qF -- "$reason" || { echo "FAIL: the reason of $check does not say: $reason"; exit 1; }
done <<EOF
$reasons
EOF
echo "ok: $check reported as $status, exit code $rc"
