include(GoogleTest)
# Faults on purpose: a plain-C plugin outside the plugin folder, loaded only by these tests.
set(_faulty_dir "${CMAKE_BINARY_DIR}/test-plugins/hardening")
hilorl_add_plugin(test_faulty SOURCES plugins/faulty.c NO_INSTALL)
target_compile_options(test_faulty PRIVATE -std=c11 -pedantic)
set_target_properties(test_faulty PROPERTIES OUTPUT_NAME faulty LIBRARY_OUTPUT_DIRECTORY "${_faulty_dir}")
set(_faulty "${_faulty_dir}/faulty.so")
set(_no_entry "${CMAKE_BINARY_DIR}/test-plugins/test_no_entry.so")
set(_defs FAULTY_PLUGIN="${_faulty}" NO_ENTRY_PLUGIN="${_no_entry}" CURRENT_DIR="${CMAKE_CURRENT_BINARY_DIR}")

add_executable(test_output_checks test_output_checks.cpp)
target_link_libraries(test_output_checks PRIVATE hilorl::core GTest::gtest_main)
target_compile_definitions(test_output_checks PRIVATE ${_defs})
add_dependencies(test_output_checks test_faulty test_no_entry hilorl_testenvs)
gtest_discover_tests(test_output_checks)

add_executable(test_c_api test_c_api.cpp test_c_api_env.cpp)
target_link_libraries(test_c_api PRIVATE hilorl::hilorl GTest::gtest_main)
target_compile_definitions(test_c_api PRIVATE ${_defs})
add_dependencies(test_c_api test_faulty test_no_entry hilorl_testenvs)
gtest_discover_tests(test_c_api)

# A crash, a hang and a bad output inside a plugin, seen from the command line.
add_test(NAME cli_plugin_faults_are_named
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_plugin_faults.sh $<TARGET_FILE:hilorl> "${_faulty}" "${_no_entry}"
          "${CMAKE_CURRENT_BINARY_DIR}/plugin-faults")
set_tests_properties(cli_plugin_faults_are_named PROPERTIES TIMEOUT 120)
add_dependencies(test_output_checks hilorl)
# Invalid command lines and configs: each a clear error naming what is wrong, none a crash or hang.
add_test(NAME cli_bad_inputs_are_named
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_bad_inputs.sh $<TARGET_FILE:hilorl> "${CMAKE_CURRENT_SOURCE_DIR}/bad_inputs.txt"
          "${CMAKE_CURRENT_BINARY_DIR}/bad-inputs")
set_tests_properties(cli_bad_inputs_are_named PROPERTIES TIMEOUT 300)
