# Run-time CPU dispatch: every target's kernels against the baseline's (test_dispatch), the
# HILORL_CPU override, and the portable binaries' instructions (check_isa.sh, and a run on an
# emulated CPU without AVX when qemu-x86_64 is installed).
add_executable(test_dispatch test_dispatch.cpp)
target_include_directories(test_dispatch PRIVATE "${PROJECT_SOURCE_DIR}/core/nn/src")
target_link_libraries(test_dispatch PRIVATE hilorl::nn hilorl_dlm_model hilorl_highway_sim GTest::gtest_main)
gtest_discover_tests(test_dispatch DISCOVERY_TIMEOUT 60)
foreach(cpu baseline avx2 avx512)
  add_test(NAME dispatch_selects_${cpu} COMMAND test_dispatch --gtest_filter=Selection.*)
  set_tests_properties(dispatch_selects_${cpu} PROPERTIES ENVIRONMENT HILORL_CPU=${cpu})
endforeach()
# The suites that exercise the kernels most, once more on the baseline kernels. Left out there:
# NnGradients.BatchOneUsesTheVectorPathAndAgrees asks the batch-1 and the batched forward to
# agree within 4 ulps, and without FMA (SSE2) they differ by 5 (the sums run in other orders);
# it runs, unchanged, on the selected target in hilorl_nn_tests.
set(_nn_filter --gtest_filter=-NnGradients.BatchOneUsesTheVectorPathAndAgrees)
add_test(NAME nn_tests_on_baseline_kernels COMMAND hilorl_nn_tests ${_nn_filter})
add_test(NAME dlm_tests_on_baseline_kernels COMMAND test_planner_dlm)
set_tests_properties(nn_tests_on_baseline_kernels dlm_tests_on_baseline_kernels PROPERTIES ENVIRONMENT HILORL_CPU=baseline)

if(NOT HILORL_NATIVE)
  # What ships (the CLI, the conformance kit, libhilorl.so, every plugin): no instruction beyond
  # plain x86-64 outside the per-target kernel sections.
  add_test(NAME portable_isa
    COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/check_isa.sh" "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_BINDIR}/hilorl"
            "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_BINDIR}/hilorl-conformance" "${CMAKE_LIBRARY_OUTPUT_DIRECTORY}"
            "${HILORL_PLUGIN_OUTPUT_DIR}")
  find_program(HILORL_QEMU_X86_64 qemu-x86_64)
  if(HILORL_QEMU_X86_64)
    # qemu64: x86-64 with SSE2 / SSE3 and nothing newer, so any AVX instruction outside the
    # dispatched kernels dies with SIGILL; Haswell: AVX2 and FMA without AVX-512.
    set(_q "${HILORL_QEMU_X86_64}" -cpu)
    add_test(NAME qemu64_nn_tests COMMAND ${_q} qemu64 $<TARGET_FILE:hilorl_nn_tests> ${_nn_filter})
    add_test(NAME qemu64_dispatch COMMAND ${_q} qemu64 $<TARGET_FILE:test_dispatch>)
    add_test(NAME qemu64_plugins COMMAND ${_q} qemu64 $<TARGET_FILE:hilorl> plugins)
    add_test(NAME qemu64_highway_rollout
      COMMAND ${_q} qemu64 $<TARGET_FILE:hilorl> rollout --env env.highway --policy random --episodes 2)
    add_test(NAME qemu64_dlm_model_tests COMMAND ${_q} qemu64 $<TARGET_FILE:test_planner_dlm> --gtest_filter=DlmModel.*)
    set_tests_properties(qemu64_dispatch PROPERTIES PASS_REGULAR_EXPRESSION "selected: baseline")
    add_test(NAME qemu_haswell_dispatch COMMAND ${_q} Haswell $<TARGET_FILE:test_dispatch>)
    set_tests_properties(qemu_haswell_dispatch PROPERTIES PASS_REGULAR_EXPRESSION "selected: avx2")
  endif()
endif()
