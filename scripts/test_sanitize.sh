#!/bin/sh
# The sanitizer pass of the tests: a second build in ./build-sanitize with AddressSanitizer and
# UndefinedBehaviorSanitizer (GCC, HILORL_SANITIZE=address,undefined; no benchmarks), then the
# tests of that subset under ctest. Any finding ends its process, so its test fails.
# The subset: the core and its loader (test_foundation, with the test environments and the
# deliberately broken plugins it loads), the config parser, the CLI, the embedding API
# (libhilorl.so) with the C host and the faulty plugin's checks, the fuzz corpora, core/nn, the
# DDPG learner and its plugin, the DLM planner, the interval predicates, highway (the simulation
# and its plugin) and the automaton algorithms (Hopcroft, decision lists, the dot writer). Not
# here (they stay in the normal build, for the time they take under the sanitizers): the
# training loop and the tests that train (the C trainer, automaton synthesis, DDPG's learning
# curve, 140 s here), Fetch, the conformance kit, the report and the experiment smoke runs.
set -eu
cd "$(dirname "$0")/.."
jobs="${HILORL_JOBS:-2}"
# Warnings are errors in the normal build only: with the sanitizers GCC 12 warns about its own
# AVX-512 headers (_mm512_undefined_ps "used uninitialized").
# -O1, as AddressSanitizer advises: on two cores this build takes about 520 s against about 840 s
# with -O3, and its tests run as fast.
# No MPI here: its tests (mpirun) stay in the normal build, and OpenMPI's libraries are not
# built with the sanitizers.
cmake -S . -B build-sanitize -DCMAKE_BUILD_TYPE=Release -DHILORL_WERROR=OFF -DHILORL_SANITIZE=address,undefined \
  -DHILORL_BUILD_BENCHMARKS=OFF -DHILORL_MPI=OFF -DCMAKE_C_FLAGS_RELEASE="-O1 -DNDEBUG" -DCMAKE_CXX_FLAGS_RELEASE="-O1 -DNDEBUG"
cmake --build build-sanitize -j"$jobs" --target hilorl hilorl_shared c_host test_foundation test_config_parse \
  test_output_checks test_c_api fuzz_config_replay fuzz_checkpoint_replay fuzz_plugin_entry_replay \
  hilorl_nn_tests hilorl_ddpg_tests test_planner_dlm test_predicates_interval test_highway test_automaton
# The tests of what was built, by suite (ctest also lists the tests of the programs not built).
# Left out: the Python hosts (an unsanitized python3 cannot load a sanitized libhilorl.so), the
# two CLI sweeps that train, and the tests above that train.
suites='Loader|PluginEntry|SearchPath|Config|ConfigParse|Blob|Fixture|OutputChecks|Statuses|CApi|CApiEnv'
suites="$suites|Nn[A-Za-z]+|Ddpg|DdpgEngine|DlmModel|DlmPlanner|PredicatesInterval|Hopcroft|DecisionList|AutomatonDot"
suites="$suites|Idm|Steering|Bicycle|Mobil|Initiation|Lanes|Spawning|Rectangles|Culling|Episode|Overtake|Skills|Performance|Plugin"
ctest --test-dir build-sanitize --output-on-failure -j"$jobs" \
  -R "^(($suites)\\..*|cli_.*|c_host_steps_env|fuzz_corpus_.*)\$" \
  -E '^(cli_bad_inputs_are_named|cli_plugin_faults_are_named|Ddpg\.ReachLearnsInAFewThousandSteps)$'
