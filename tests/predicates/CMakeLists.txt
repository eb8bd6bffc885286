add_executable(test_predicates_interval test_interval.cpp)
target_include_directories(test_predicates_interval PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../planner)
target_link_libraries(test_predicates_interval PRIVATE hilorl::abi GTest::gtest_main ${CMAKE_DL_LIBS})
target_compile_definitions(test_predicates_interval PRIVATE
  PREDICATES_PLUGIN="$<TARGET_FILE:hilorl_predicates_interval>")
add_dependencies(test_predicates_interval hilorl_predicates_interval)
gtest_discover_tests(test_predicates_interval)
