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
rm -rf "$work" && mkdir -p "$work" || exit 1
"$make_fixture" "$work/run" >/dev/null || { echo "FAIL: make_fixture failed" >&2; exit 1; }
page="file://$(cd "$work/run" && pwd)/report.html"
run_browser() {  # extra chromium arguments...
  profile=$(mktemp -d "$work/profile.XXXXXX")
  timeout 25 "$browser" --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
    --disable-background-networking --disable-component-update --disable-sync --disable-extensions \
    --disable-dev-shm-usage --user-data-dir="$profile" --enable-logging=stderr --v=0 "$@"
}
# One browser start for both the DOM and the screenshot (start-up dominates the time).
run_browser --window-size=1280,2400 --screenshot="$work/shot.png" --dump-dom "$page" >"$work/dom.html" 2>"$work/console.log"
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
grep -q 'fixture-q2' "$work/dom.html" || { echo "FAIL: the automaton figure is not in the rendered DOM" >&2; exit 1; }
if grep -E 'Uncaught|:CONSOLE[:(].*([Ee]rror|[Ff]ailed)|Refused to|Not allowed to load' "$work/console.log"; then
  echo "FAIL: errors in the browser console (above)" >&2; exit 1
fi
if [ ! -s "$work/shot.png" ] || [ "$(head -c 8 "$work/shot.png" | od -An -tx1 | tr -d ' \n')" != "89504e470d0a1a0a" ]; then
  echo "FAIL: no PNG screenshot" >&2; tail -20 "$work/console.log" >&2; exit 1
fi
echo "ok: $page rendered in $browser ($(grep -o 'data-svgs="[0-9]*"' "$work/dom.html"), screenshot $(wc -c <"$work/shot.png") bytes)"
