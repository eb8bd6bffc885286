#!/bin/sh
# check_installed_kit.sh BUILD EXAMPLE WORK: the kit is installed with the runtime, and a
# third-party plugin built only against the installed package passes it (the installed kit finds
# the installed environments for context, with no environment variable).
set -eu
build="$1"; example="$2"; work="$3"
rm -rf "$work"; mkdir -p "$work"
prefix="$work/prefix"
cmake --install "$build" --prefix "$prefix" > "$work/install.log"
unset HILORL_PLUGIN_PATH || true
cd "$work"
test -x "$prefix/bin/hilorl-conformance" || { echo "FAIL: hilorl-conformance is not installed"; exit 1; }
cmake -S "$example" -B "$work/example" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release > "$work/example.log"
cmake --build "$work/example" >> "$work/example.log"
plugin=$(ls "$work"/example/*.so | head -n 1)
"$prefix/bin/hilorl-conformance" "$plugin" --seed 1 --junit "$work/example.xml"
# And an installed plugin, checked by the installed kit.
"$prefix/bin/hilorl-conformance" "$(ls "$prefix"/lib*/hilorl/plugins/hilorl_testenvs.so "$prefix"/lib/*/hilorl/plugins/hilorl_testenvs.so 2>/dev/null | head -n 1)" --seed 1
echo "installed kit check passed"
