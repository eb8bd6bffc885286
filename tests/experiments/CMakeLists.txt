# The experiments of docs/experiments with tiny budgets (the real runs are not tests).
add_test(NAME experiments_smoke
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/smoke.sh $<TARGET_FILE:hilorl> ${CMAKE_SOURCE_DIR}/docs/experiments
                 ${CMAKE_CURRENT_BINARY_DIR}/smoke)

# The experiments resolve to the configs docs/results.md reports.
include(GoogleTest)
add_executable(test_experiment_configs test_configs.cpp)
target_link_libraries(test_experiment_configs PRIVATE hilorl::core GTest::gtest_main)
target_compile_definitions(test_experiment_configs PRIVATE HILORL_EXPERIMENTS_DIR="${CMAKE_SOURCE_DIR}/docs/experiments")
gtest_discover_tests(test_experiment_configs)
