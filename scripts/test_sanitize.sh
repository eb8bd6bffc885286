#!/bin/sh
# The sanitizer pass of the tests: a second build in ./build-sanitize with AddressSanitizer and
# UndefinedBehaviorSanitizer (GCC, HILORL_SANITIZE=address,undefined; no benchmarks), then the
# tests of that subset under ctest. Any finding ends its process, so its test fails.
# The subset: the core and its loader, the embedding API (bindings_c) with the C hosts, the test
# environments (envs/testenvs, envs/classic), highway, the training loop over them (with the
# predicate, planner and policy plugins it loads) and the fuzz corpora; Fetch (Bullet, ODE), the
# conformance kit, the report and the experiment smoke runs stay in the normal build only.
set -eu
cd "$(dirname "$0")/.."
jobs="${HILORL_JOBS:-2}"
# Warnings are errors in the normal build only: with the sanitizers GCC 12 warns about its own
# AVX-512 headers (_mm512_undefined_ps "used uninitialized").
cmake -S . -B build-sanitize -DCMAKE_BUILD_TYPE=Release -DHILORL_WERROR=OFF -DHILORL_SANITIZE=address,undefined \
  -DHILORL_BUILD_BENCHMARKS=OFF
cmake --build build-sanitize -j"$jobs" --target hilorl hilorl_shared c_host c_train test_foundation test_config_parse \
  fuzz_config_replay fuzz_checkpoint_replay fuzz_plugin_entry_replay hilorl_nn_tests test_highway test_loop
# The tests whose programs were built (gtest's are listed only for the built executables): every
# gtest test, the CLI and C host tests, the fuzz corpora. The Python hosts are left out: an
# unsanitized python3 cannot load a sanitized libhilorl.so.
ctest --test-dir build-sanitize --output-on-failure -j"$jobs" \
  -E '^(plugin_symbols|python_.*|install_and_third_party_plugin|conformance_.*|report\..*|experiments_smoke)$'
