include(GoogleTest)
add_executable(test_loop test_loop.cpp)
target_link_libraries(test_loop PRIVATE hilorl::core GTest::gtest_main)
add_dependencies(test_loop hilorl_testenvs hilorl_classic hilorl_highway hilorl_predicates_interval hilorl_planner_dlm hilorl_policy_ddpg)
gtest_discover_tests(test_loop PROPERTIES TIMEOUT 600)

add_executable(test_selection test_selection.cpp)
target_link_libraries(test_selection PRIVATE hilorl::core GTest::gtest_main)
gtest_discover_tests(test_selection)
