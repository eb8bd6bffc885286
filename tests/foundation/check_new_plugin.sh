#!/bin/sh
# A plugin author, from the installed prefix only: `hilorl new-plugin` for every kind and
# language, each skeleton built unchanged with find_package(hilorl) (the C ones with nlohmann-json
# out of reach), its own ctest running the installed kit (CONFORMS), `describe` on it, and
# env.waypoints trained with a new predicate appended through "predicates+".
set -eu
build="$1"; work="$2"
rm -rf "$work"; mkdir -p "$work"
prefix="$work/prefix"
cmake --install "$build" --prefix "$prefix" > "$work/install.log"
unset HILORL_PLUGIN_PATH || true
cd "$work"   # not the build tree: nothing may be found relative to the current directory
hilorl="$prefix/bin/hilorl"
fail() { echo "FAIL: $*"; exit 1; }

for doc in config.md conformance.md abi.md; do
  test -f "$prefix/share/doc/hilorl/$doc" || fail "share/doc/hilorl/$doc is not installed"
done

# Bad input: a clear error, nothing written.
if "$hilorl" new-plugin "car ahead" --kind predicates 2> err.txt; then fail "a name with a space was accepted"; fi
grep -q "has a space at position 4" err.txt || { cat err.txt; fail "the error does not name the space"; }
if "$hilorl" new-plugin interval --kind predicates 2> err.txt; then fail "a shipped id was accepted"; fi
grep -q "the id predicates.interval is taken" err.txt || { cat err.txt; fail "the error does not name the taken id"; }
mkdir -p taken && touch taken/keep
if "$hilorl" new-plugin ok --kind env --out taken 2> err.txt; then fail "a non-empty folder was overwritten"; fi
grep -q "taken exists and is not an empty folder" err.txt || { cat err.txt; fail "the error does not name the folder"; }

# Eight skeletons, built in two projects that include them unchanged (one configure each): the C
# ones with nlohmann-json disabled, as a C-only machine has it.
for lang in c cpp; do
  mkdir -p "$lang"
  printf 'cmake_minimum_required(VERSION 3.25)\nproject(skeletons LANGUAGES NONE)\nenable_testing()\n' > "$lang/CMakeLists.txt"
  for kind in predicates env policy planner; do
    "$hilorl" new-plugin "sk_$lang" --kind "$kind" --lang "$lang" --out "$lang/$kind" > /dev/null
    echo "add_subdirectory($kind)" >> "$lang/CMakeLists.txt"
  done
done
cmake -S c -B c/build -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_DISABLE_FIND_PACKAGE_nlohmann_json=TRUE -DCMAKE_C_FLAGS="-Wall -Wextra -Werror" > c.log
cmake -S cpp -B cpp/build -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_CXX_FLAGS="-Wall -Wextra -Werror" > cpp.log
cmake --build c/build -j2 >> c.log || { cat c.log; fail "a C skeleton does not build"; }
cmake --build cpp/build -j2 >> cpp.log || { cat cpp.log; fail "a C++ skeleton does not build"; }
for lang in c cpp; do
  for kind in predicates env policy planner; do
    # The skeleton's own test: the installed kit on its plugin.
    ctest --test-dir "$lang/build/$kind" -V > "kit-$lang-$kind.log" 2>&1 || { cat "kit-$lang-$kind.log"; fail "$kind ($lang) does not conform"; }
    grep -q "CONFORMS" "kit-$lang-$kind.log" || { cat "kit-$lang-$kind.log"; fail "$kind ($lang): no CONFORMS"; }
    echo "$kind.sk_$lang ($lang): CONFORMS"
  done
done

# The author's next steps: describe the predicate, then train with it appended to the defaults.
pred="$work/c/build/predicates/sk_c_predicates.so"
"$hilorl" --plugin "$pred" describe predicates.sk_c > describe.txt
grep -q "threshold = 0.0 (number): the value the first feature must exceed" describe.txt || { cat describe.txt; fail "describe does not show the threshold key and its meaning"; }
echo '{"predicates+": [{"id": "predicates.sk_c"}]}' > with_predicate.json
"$hilorl" --plugin "$pred" train --env env.waypoints --config with_predicate.json \
  --set pretrain.steps=500 --set planner_training.epochs=2 --set joint.epochs=1 --set eval.episodes=5 \
  --out run > train.log 2>&1 || { cat train.log; fail "training with the appended predicate failed"; }
# Appended, the environment's default generator kept.
grep -q '"predicates.sk_c"' run/config.json || fail "the run's config lacks the appended predicate"
grep -q '"predicates.interval"' run/config.json || fail "the appended predicate replaced the default ones"
echo "new-plugin check passed"
