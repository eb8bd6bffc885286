#!/bin/sh
# Install into a fresh prefix; the installed hilorl finds its plugins with no environment
# variable; a third-party plugin builds with find_package(hilorl), loads, and passes the installed
# conformance kit (which finds the installed environments for context on its own); the installed
# Python package uses the installed runtime.
set -eu
build="$1"; example="$2"; work="$3"
rm -rf "$work"; mkdir -p "$work"
prefix="$work/prefix"
cmake --install "$build" --prefix "$prefix" > "$work/install.log"
unset HILORL_PLUGIN_PATH || true
cd "$work"   # not the build tree: nothing may be found relative to the current directory
"$prefix/bin/hilorl" plugins | tee plugins.txt
grep -q "env.waypoints" plugins.txt
grep -q "$prefix/lib" plugins.txt
test -f "$prefix/include/hilorl/abi.h" && test -f "$prefix/include/hilorl/hilorl.h"
test -n "$(ls "$prefix"/lib*/pkgconfig/hilorl.pc "$prefix"/lib/*/pkgconfig/hilorl.pc 2>/dev/null)"
cmake -S "$example" -B "$work/example" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release > "$work/example.log"
cmake --build "$work/example" >> "$work/example.log"
"$prefix/bin/hilorl" --plugin "$work/example/nearer_predicates.so" plugins | tee plugins2.txt
grep -q "predicates.nearer" plugins2.txt
test -x "$prefix/bin/hilorl-conformance" || { echo "FAIL: hilorl-conformance is not installed"; exit 1; }
"$prefix/bin/hilorl-conformance" "$work/example/nearer_predicates.so" --seed 1 --junit "$work/example.xml"
"$prefix/bin/hilorl-conformance" "$(ls "$prefix"/lib*/hilorl/plugins/hilorl_testenvs.so "$prefix"/lib/*/hilorl/plugins/hilorl_testenvs.so 2>/dev/null | head -n 1)" --seed 1
# The Python package, when the build made it: it uses the installed runtime and plugins.
for pkg in "$prefix"/lib*/python3/dist-packages; do
  [ -d "$pkg/hilorl" ] || continue
  PYTHONPATH="$pkg" "${HILORL_PYTHON:-/usr/bin/python3}" -c "import hilorl; files = {c['file'] for c in hilorl.plugins()}; \
assert files and all(f.startswith('$prefix/lib') for f in files), files; hilorl.make('env.waypoints').reset(seed=1)"
  echo "installed Python package: $pkg/hilorl"
done
echo "install check passed"
