#!/bin/sh
# check_reports.sh KIT PLUGIN_DIR OUT_DIR: the JUnit report of a failing run is well formed and
# counts the failure; the text report prints the replay command with the seed.
kit="$1"; dir="$2"; out="$3"
mkdir -p "$out"
xml="$out/nondet.xml"
rm -f "$xml"
text=$("$kit" "$dir/env_nondet_reset.so" --seed 77 --junit "$xml")
rc=$?
echo "$text"
[ "$rc" -ne 0 ] || { echo "FAIL: expected a non-zero exit code"; exit 1; }
[ -s "$xml" ] || { echo "FAIL: no JUnit file"; exit 1; }
cat "$xml"
grep -q '<testsuite name="hilorl-conformance"' "$xml" || { echo "FAIL: no testsuite element"; exit 1; }
grep -Eq 'failures="[1-9]' "$xml" || { echo "FAIL: the failure is not counted"; exit 1; }
grep -q '<testcase classname="env.point_broken" name="env.determinism"' "$xml" || { echo "FAIL: no testcase for the check"; exit 1; }
grep -q '<failure message=' "$xml" || { echo "FAIL: no failure element"; exit 1; }
[ "$(grep -c '<testcase' "$xml")" -eq "$(grep -o 'tests="[0-9]*"' "$xml" | tr -dc 0-9)" ] || { echo "FAIL: tests= does not match"; exit 1; }
echo "$text" | grep -q "replay: hilorl-conformance .*env_nondet_reset.so --component env.point_broken --check env.determinism --seed 77" ||
  { echo "FAIL: no replay line with the seed"; exit 1; }
# A clean plugin writes a report without failures.
"$kit" "$dir/env_ok.so" --seed 77 --junit "$out/ok.xml" >/dev/null || { echo "FAIL: env_ok does not conform"; exit 1; }
grep -q 'failures="0" errors="0"' "$out/ok.xml" || { echo "FAIL: clean report counts failures"; exit 1; }
echo "ok: reports"
