#!/bin/sh
# Every plugin in the folder exports exactly one dynamic symbol: hlr_plugin_entry.
dir="$1"
status=0
found=0
for f in "$dir"/*.so; do
  [ -e "$f" ] || continue
  found=1
  syms=$(nm -D --defined-only "$f" | awk '{print $3}' | sort | tr '\n' ' ')
  if [ "$syms" != "hlr_plugin_entry " ]; then
    echo "FAIL: $f exports: $syms"
    status=1
  else
    echo "ok: $f"
  fi
done
[ $found = 1 ] || { echo "no plugins in $dir"; exit 1; }
exit $status
