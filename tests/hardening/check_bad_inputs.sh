#!/bin/sh
# Every invalid input in bad_inputs.txt must end in a clear error: exit status 1-127 (not 0, not
# a signal, not the watchdog), within the time limit, with a short message on stderr that
# contains the line's fragment (what is wrong and where).
# usage: check_bad_inputs.sh HILORL CASES WORKDIR
set -u
H="$1" cases="$2" W="$3"
rm -rf "$W" && mkdir -p "$W/emptydir"
# The files the cases read.
: >"$W/empty.json"
printf '   \n' >"$W/blank.json"
printf '{"seed": 1}\0garbage' >"$W/nul.json"
printf '[1, 2]' >"$W/array.json"
printf '{"seed": ' >"$W/truncated.json"
printf '{"seed": 1, "seed": 2}' >"$W/dup.json"
printf '{"ppo": {"lr": 1e400}}' >"$W/huge.json"
python3 -c "print('{\"a\":' * 100000 + '1' + '}' * 100000)" >"$W/deep.json"
python3 -c "print('{\"a\":' * 50000 + '1' + '}' * 50000)" >"$W/deep50k.json"
python3 -c "print('{\"env\": {\"config\": ' + '{\"a\":' * 100000 + '1' + '}' * 100000 + '}}')" >"$W/deepenv.json"
# A small finished run, then copies of it broken in different ways.
"$H" train --env env.waypoints --out "$W/run" --set pretrain.steps=300 --set pretrain.eval_every=150 \
  --set planner_training.epochs=1 --set joint.epochs=1 --set eval.episodes=5 >/dev/null 2>"$W/run.err" ||
  { echo "setup run failed"; cat "$W/run.err"; exit 1; }
cp -r "$W/run" "$W/edited" && sed -i 's/"volley": 4/"volley": 5/' "$W/edited/config.json"
cp -r "$W/run" "$W/cut" && head -c 100 "$W/run/checkpoint.bin" >"$W/cut/checkpoint.bin"
mkdir -p "$W/notplugins" && cp "$(dirname "$H")/../lib/libhilorl.so" "$W/notplugins/" 2>/dev/null || true

n=0 failed=0
while IFS= read -r line; do
  case "$line" in ''|'#'*) continue ;; esac
  fragment=$(printf '%s' "${line%%|*}" | sed "s|\\\$W|$W|g") args="${line#*|}"
  n=$((n + 1))
  eval "timeout 120 \"\$H\" $args" >"$W/out" 2>"$W/err"
  rc=$?
  size=$(wc -c <"$W/err")
  if [ "$rc" -eq 0 ] || [ "$rc" -ge 124 ]; then
    echo "FAIL [$args]: exit status $rc"; head -c 600 "$W/err"; failed=$((failed + 1))
  elif ! grep -qF -- "$fragment" "$W/err"; then
    echo "FAIL [$args]: stderr lacks '$fragment':"; head -c 600 "$W/err"; echo; failed=$((failed + 1))
  elif [ "$size" -gt 2000 ]; then
    echo "FAIL [$args]: a $size-byte message"; failed=$((failed + 1))
  else
    echo "ok   [$args] -> $(head -1 "$W/err" | cut -c1-160)"
  fi
done <"$cases"
echo "$n invalid inputs, $((n - failed)) with a clear error, $failed not"
[ "$failed" -eq 0 ]
