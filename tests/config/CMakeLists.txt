include(GoogleTest)
add_executable(test_config_parse test_config_parse.cpp test_config_reference.cpp)
target_link_libraries(test_config_parse PRIVATE hilorl::core GTest::gtest_main)
target_compile_definitions(test_config_parse PRIVATE HILORL_CONFIG_REFERENCE="${CMAKE_SOURCE_DIR}/docs/config.md")
gtest_discover_tests(test_config_parse)

# The command line reports an empty or NUL-damaged config file by name.
file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/empty.json" "")
add_test(NAME cli_empty_config_file COMMAND sh -c
  "$<TARGET_FILE:hilorl> train --config '${CMAKE_CURRENT_BINARY_DIR}/empty.json' --out '${CMAKE_CURRENT_BINARY_DIR}/unused' 2>&1 | grep -q 'config file .*empty.json is empty'")
add_test(NAME cli_env_config_nul_byte COMMAND sh -c
  "printf '{}\\000{\"radius\": 1}' > nul.json && $<TARGET_FILE:hilorl> rollout --env env.waypoints --env-config nul.json 2>&1 | grep -q 'nul.json: NUL byte at byte offset 2'")
