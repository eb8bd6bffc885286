#!/bin/sh
# check_chromium.sh MAKE_FIXTURE WORKDIR: write the fixture report and load it in headless
# Chromium: the page's load handler must mark it rendered (no script error, every image decoded),
# the console must show no error, and a screenshot must come out as a PNG.
set -u
make_fixture=$1
work=$2
browser=""
for b in chromium chromium-browser google-chrome; do
  if command -v "$b" >/dev/null 2>&1; then browser=$b; break; fi
done
if [ -z "$browser" ]; then
  echo "FAIL: headless Chromium is required for this test and was not found on PATH (install the Debian package 'chromium')" >&2
  exit 1
fi
command -v dot >/dev/null 2>&1 || { echo "FAIL: Graphviz's dot is required to draw the automaton figure (install the Debian package 'graphviz')" >&2; exit 1; }
rm -rf "$work" && mkdir -p "$work" || exit 1
# The automaton figure drawn as a synthesis draws it, from the fixture's states and rules.
"$make_fixture" "$work/run" --graphviz >/dev/null || { echo "FAIL: make_fixture failed" >&2; exit 1; }
page="file://$(cd "$work/run" && pwd)/report.html"
run_browser() {  # extra chromium arguments...
  profile=$(mktemp -d "$work/profile.XXXXXX")
  timeout 25 "$browser" --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
    --disable-background-networking --disable-component-update --disable-sync --disable-extensions \
    --disable-dev-shm-usage --user-data-dir="$profile" --enable-logging=stderr --v=0 "$@"
}
# One browser start for both the DOM and the screenshot (start-up dominates the time).
run_browser --window-size=1400,2400 --screenshot="$work/shot.png" --dump-dom "$page" >"$work/dom.html" 2>"$work/console.log"
rc=$?
if [ $rc -ne 0 ]; then
  echo "FAIL: $browser --dump-dom exited with $rc" >&2; tail -20 "$work/console.log" >&2; exit 1
fi
if ! grep -q 'data-rendered="ok"' "$work/dom.html"; then
  echo "FAIL: the page did not mark itself rendered; body:" >&2
  grep -o '<body[^>]*>' "$work/dom.html" >&2
  tail -20 "$work/console.log" >&2
  exit 1
fi
grep -q 'data-broken-images="0"' "$work/dom.html" || { echo "FAIL: broken images" >&2; exit 1; }
grep -q '<title>q2</title>' "$work/dom.html" || { echo "FAIL: the automaton figure is not in the rendered DOM" >&2; exit 1; }
# At 1400 px the automaton section stays within the page, its figure at a readable scale, and
# every state and every rule (in words and as a formula) is on the page.
attr() { grep -o "data-$1=\"[0-9.]*\"" "$work/dom.html" | head -1 | sed 's/.*="\(.*\)"/\1/'; }
right=$(attr automaton-right); pagew=$(attr page-width); scale=$(attr automaton-figure-scale)
if [ -z "$right" ] || [ -z "$pagew" ] || [ -z "$scale" ]; then
  echo "FAIL: the page did not measure its automaton section (right '$right', page '$pagew', scale '$scale')" >&2; exit 1
fi
if [ "$right" -gt "$pagew" ]; then
  echo "FAIL: the automaton section reaches x = $right px, past the page's $pagew px" >&2; exit 1
fi
if ! awk -v s="$scale" 'BEGIN { exit !(s >= 0.6) }'; then
  echo "FAIL: the automaton figure is drawn at $scale of its size (too small to read)" >&2; exit 1
fi
while IFS= read -r text; do
  grep -qF -- "$text" "$work/dom.html" || { echo "FAIL: '$text' is not on the rendered page" >&2; exit 1; }
done <"$work/run/expected_texts.txt"
if grep -E 'Uncaught|:CONSOLE[:(].*([Ee]rror|[Ff]ailed)|Refused to|Not allowed to load' "$work/console.log"; then
  echo "FAIL: errors in the browser console (above)" >&2; exit 1
fi
if [ ! -s "$work/shot.png" ] || [ "$(head -c 8 "$work/shot.png" | od -An -tx1 | tr -d ' \n')" != "89504e470d0a1a0a" ]; then
  echo "FAIL: no PNG screenshot" >&2; tail -20 "$work/console.log" >&2; exit 1
fi
echo "ok: $page rendered in $browser (automaton section to $right of $pagew px, figure at $scale) ($(grep -o 'data-svgs="[0-9]*"' "$work/dom.html"), screenshot $(wc -c <"$work/shot.png") bytes)"
