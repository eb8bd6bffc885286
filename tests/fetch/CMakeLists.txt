# Fetch tests: both engine plugins and the expert pack, driven through the C ABI (loaded by the core).
foreach(_t fetch_env_test fetch_expert_test)
  add_executable(${_t} ${_t}.cpp)
  target_link_libraries(${_t} PRIVATE hilorl::core GTest::gtest_main)
  target_compile_definitions(${_t} PRIVATE
    HLR_FETCH_BULLET_PLUGIN="$<TARGET_FILE:hilorl_fetch_bullet>"
    HLR_FETCH_ODE_PLUGIN="$<TARGET_FILE:hilorl_fetch_ode>"
    HLR_FETCH_EXPERT_PLUGIN="$<TARGET_FILE:hilorl_predicates_fetch_expert>"
    HLR_PREDICATES_INTERVAL_PLUGIN="$<TARGET_FILE:hilorl_predicates_interval>")
  add_dependencies(${_t} hilorl_fetch_bullet hilorl_fetch_ode hilorl_predicates_fetch_expert hilorl_predicates_interval)
  gtest_discover_tests(${_t} DISCOVERY_TIMEOUT 60)
endforeach()

# A reduced pipeline through the core (pre-training, planner, joint, evaluation) must learn.
add_executable(fetch_pipeline_test fetch_pipeline_test.cpp)
target_link_libraries(fetch_pipeline_test PRIVATE hilorl::core GTest::gtest_main)
add_dependencies(fetch_pipeline_test hilorl_fetch_bullet hilorl_predicates_interval hilorl_planner_dlm hilorl_policy_ddpg)
gtest_discover_tests(fetch_pipeline_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
