# ABI compatibility: one C environment built against the ABI 1.1 headers kept in abi_1_1/ (a
# plugin written before the extensions) and against the current headers (the extensions and the
# host's config service); the host must see the same environment through both.
include(GoogleTest)
set(_dir "${CMAKE_BINARY_DIR}/abi-compat-plugins")

# Built without hilorl::abi, so that only the 1.1 headers are seen.
add_library(abi_corridor_1_1 MODULE plugins/corridor.c)
target_include_directories(abi_corridor_1_1 PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/abi_1_1)
target_compile_definitions(abi_corridor_1_1 PRIVATE CORRIDOR_ABI_1_1)
hilorl_add_plugin(abi_corridor_1_2 SOURCES plugins/corridor.c NO_INSTALL)
foreach(_t abi_corridor_1_1 abi_corridor_1_2)
  set_target_properties(${_t} PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY "${_dir}" C_VISIBILITY_PRESET hidden)
  target_compile_options(${_t} PRIVATE -std=c11 -pedantic -Werror)
  target_link_libraries(${_t} PRIVATE m)
endforeach()
set_target_properties(abi_corridor_1_1 PROPERTIES OUTPUT_NAME corridor_1_1)
set_target_properties(abi_corridor_1_2 PROPERTIES OUTPUT_NAME corridor_1_2)

add_executable(test_abi_compat test_abi_compat.cpp test_host_config.cpp)
target_link_libraries(test_abi_compat PRIVATE hilorl::core GTest::gtest_main)
add_dependencies(test_abi_compat abi_corridor_1_1 abi_corridor_1_2)
target_compile_definitions(test_abi_compat PRIVATE COMPAT_DIR="${_dir}")
gtest_discover_tests(test_abi_compat)

# The conformance kit passes on both builds, and catches the 1.2 build's defects.
set(_expect "${CMAKE_SOURCE_DIR}/tests/conformance/expect.sh")
set(_kit $<TARGET_FILE:hilorl-conformance>)
foreach(_v 1_1 1_2)
  add_test(NAME abi_compat_conforms_${_v} COMMAND sh ${_expect} ${_kit} "${_dir}/corridor_${_v}.so" - pass)
  set_tests_properties(abi_compat_conforms_${_v} PROPERTIES LABELS conformance TIMEOUT 120)
endforeach()
add_test(NAME abi_compat_kit_small_extension COMMAND sh ${_expect} ${_kit} "${_dir}/corridor_1_2.so" env.spec fail
  --reason "extension 'hilorl.env.state/1' has struct_size 12, less than the 24 bytes of its version 1"
  --config "{\"defect\": \"small_extension\"}")
add_test(NAME abi_compat_kit_incomplete_extension COMMAND sh ${_expect} ${_kit} "${_dir}/corridor_1_2.so" env.spec fail
  --reason "extension 'hilorl.env.render-svg/1' is incomplete: its render is NULL" --config "{\"defect\": \"incomplete_extension\"}")
add_test(NAME abi_compat_kit_both_ways COMMAND sh ${_expect} ${_kit} "${_dir}/corridor_1_2.so" env.spec fail
  --reason "has get_extension but also fills the ABI 1.1 fields" --config "{\"defect\": \"both_ways\"}")
set_tests_properties(abi_compat_kit_small_extension abi_compat_kit_incomplete_extension abi_compat_kit_both_ways
  PROPERTIES LABELS conformance TIMEOUT 120)

# The whole pipeline (pre-training, planner, joint, evaluation) on the two builds: the same
# metrics to the byte, so the host reads the 1.1 way exactly as the extensions.
set(_train "HILORL_PLUGIN_PATH=${_dir} $<TARGET_FILE:hilorl> train --seed 0 --set pretrain.steps=300 --set pretrain.eval_every=100 --set planner_training.epochs=2 --set joint.epochs=1 --set eval.episodes=4")
add_test(NAME abi_compat_trains_alike COMMAND sh -c
  "rm -rf run_1_1 run_1_2 && ${_train} --env env.c_corridor_1_1 --out run_1_1 > /dev/null && ${_train} --env env.c_corridor --out run_1_2 > /dev/null && cmp run_1_1/metrics.csv run_1_2/metrics.csv")
set_tests_properties(abi_compat_trains_alike PROPERTIES TIMEOUT 300)
