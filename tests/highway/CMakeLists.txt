# Tests of the highway simulation library and the env.highway plugin (loaded by the core).
add_executable(test_highway test_physics.cpp test_collision.cpp test_episode.cpp test_plugin.cpp test_alignment.cpp)
target_link_libraries(test_highway PRIVATE hilorl_highway_sim hilorl::core GTest::gtest_main nlohmann_json::nlohmann_json)
target_compile_definitions(test_highway PRIVATE HIGHWAY_PLUGIN_PATH="$<TARGET_FILE:hilorl_highway>"
  # golden traces of highway-env (scripts/highway_traces.py)
  HIGHWAY_TRACE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/traces"
  # highway-env's episode statistics (scripts/highway_distribution.py)
  HIGHWAY_DISTRIBUTION_DIR="${CMAKE_CURRENT_SOURCE_DIR}/distribution")
add_dependencies(test_highway hilorl_highway)
include(GoogleTest)
gtest_discover_tests(test_highway DISCOVERY_TIMEOUT 60)
