include(GoogleTest)
# Deliberately broken plugins live outside the plugin folder, so only the tests load them.
set(_bad_dir "${CMAKE_BINARY_DIR}/test-plugins")
foreach(_p bad_abi c_plugin)
  if(_p STREQUAL "c_plugin")
    hilorl_add_plugin(test_${_p} SOURCES plugins/${_p}.c NO_INSTALL)
    target_compile_options(test_${_p} PRIVATE -std=c11 -pedantic -Werror)
  else()
    hilorl_add_plugin(test_${_p} SOURCES plugins/${_p}.cpp NO_INSTALL)
  endif()
  set_target_properties(test_${_p} PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${_bad_dir}")
endforeach()
foreach(_p dup_a dup_b)
  hilorl_add_plugin(test_${_p} SOURCES plugins/dup.cpp NO_INSTALL)
  set_target_properties(test_${_p} PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${_bad_dir}")
endforeach()
add_library(test_no_entry MODULE plugins/no_entry.cpp)
set_target_properties(test_no_entry PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY "${_bad_dir}")

# The ABI headers compile as C11 and as C++20 with warnings as errors.
add_library(test_abi_headers OBJECT abi_headers.c abi_headers.cpp)
target_link_libraries(test_abi_headers PRIVATE hilorl::sdk)
target_compile_options(test_abi_headers PRIVATE -Werror $<$<COMPILE_LANGUAGE:C>:-pedantic>)

add_executable(test_foundation test_loader.cpp test_sdk.cpp test_waypoints.cpp test_describe.cpp $<TARGET_OBJECTS:test_abi_headers>)
target_link_libraries(test_foundation PRIVATE hilorl::core GTest::gtest_main)
add_dependencies(test_foundation test_bad_abi test_c_plugin test_dup_a test_dup_b test_no_entry hilorl_testenvs)
target_compile_definitions(test_foundation PRIVATE
  BAD_DIR="${_bad_dir}" PLUGIN_DIR="${HILORL_PLUGIN_OUTPUT_DIR}" CURRENT_DIR="${CMAKE_CURRENT_BINARY_DIR}")
gtest_discover_tests(test_foundation)

# Every shipped plugin exports exactly one dynamic symbol.
add_test(NAME plugin_symbols COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_symbols.sh "${HILORL_PLUGIN_OUTPUT_DIR}")
# The CLI, the C host and the Python host.
add_test(NAME cli_plugins_lists_waypoints COMMAND sh -c "$<TARGET_FILE:hilorl> plugins --json | grep -q '\"env.waypoints\"'")
add_test(NAME cli_plugins_json_has_config COMMAND sh -c "$<TARGET_FILE:hilorl> plugins --json | grep -q '\"vehicles_count\": 50'")
add_test(NAME cli_describe_highway COMMAND sh -c
  "$<TARGET_FILE:hilorl> describe env.highway > d.txt && grep -q '6  ahead_x  \\[-40.0, 40.0\\]' d.txt && grep -q 'vehicles_count = 50' d.txt && $<TARGET_FILE:hilorl> describe env.highway --json | grep -q '\"merge_left\"'")
add_test(NAME cli_rollout_json COMMAND sh -c
  "$<TARGET_FILE:hilorl> rollout --env env.waypoints --episodes 5 --json > rollout.json && for k in episodes mean_return mean_length metrics steps_per_second; do grep -q \\\"$k\\\" rollout.json || exit 1; done")
add_test(NAME cli_bad_config_names_key COMMAND sh -c
  "$<TARGET_FILE:hilorl> rollout --env env.waypoints --env-config '{\"radus\": 1}' 2>&1 | grep -q \"unknown config key 'env.waypoints.radus' (did you mean 'radius'?)\"")
add_test(NAME c_host_steps_env COMMAND c_host env.waypoints)
set_tests_properties(c_host_steps_env PROPERTIES PASS_REGULAR_EXPRESSION "episode: 60 steps")
add_test(NAME c_train_pipeline COMMAND c_train ${CMAKE_CURRENT_BINARY_DIR}/c-train-run
  "{\"pretrain\": {\"steps\": 1500, \"eval_every\": 500}, \"planner_training\": {\"epochs\": 3}, \"joint\": {\"epochs\": 1}, \"eval\": {\"episodes\": 10}}")
set_tests_properties(c_train_pipeline PROPERTIES PASS_REGULAR_EXPRESSION "automaton: \\{.*\"states\".*progress callbacks: [1-9]")
find_program(PYTHON3 python3)
if(PYTHON3)
  add_test(NAME python_host_steps_env COMMAND ${PYTHON3} ${CMAKE_SOURCE_DIR}/examples/embed_python/host.py $<TARGET_FILE:hilorl_shared>)
  set_tests_properties(python_host_steps_env PROPERTIES PASS_REGULAR_EXPRESSION "episode: 60 steps")
  add_test(NAME python_train_pipeline COMMAND ${PYTHON3} ${CMAKE_SOURCE_DIR}/examples/embed_python/train.py
    $<TARGET_FILE:hilorl_shared> ${CMAKE_CURRENT_BINARY_DIR}/py-train-run)
  set_tests_properties(python_train_pipeline PROPERTIES PASS_REGULAR_EXPRESSION "automaton: [0-9]+ states.*progress callbacks: [1-9]")
endif()
# Install into a fresh prefix, build the third-party plugin against it, load it with the installed hilorl.
add_test(NAME install_and_third_party_plugin COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_install.sh
  "${CMAKE_BINARY_DIR}" "${CMAKE_SOURCE_DIR}/examples/custom_predicates" "${CMAKE_CURRENT_BINARY_DIR}/install-check")
set_tests_properties(install_and_third_party_plugin PROPERTIES LABELS "install;conformance" RUN_SERIAL TRUE TIMEOUT 300)
if(HILORL_PYTHON_BUILT)
  set_property(TEST install_and_third_party_plugin APPEND PROPERTY ENVIRONMENT "HILORL_PYTHON=${HILORL_PYTHON_EXECUTABLE}")
  set_property(TEST install_and_third_party_plugin APPEND PROPERTY PASS_REGULAR_EXPRESSION "installed Python package: .*install check passed")
endif()
# A plugin author from the installed prefix: every `hilorl new-plugin` skeleton builds, conforms
# under its own ctest, and a new predicate trains env.waypoints.
add_test(NAME install_new_plugin_skeletons COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_new_plugin.sh
  "${CMAKE_BINARY_DIR}" "${CMAKE_CURRENT_BINARY_DIR}/new-plugin-check")
set_tests_properties(install_new_plugin_skeletons PROPERTIES LABELS "install;conformance" RUN_SERIAL TRUE TIMEOUT 400)
