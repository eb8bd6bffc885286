# The conformance kit's own tests: deliberately broken plugins (each must be caught by the right
# check, with a non-zero exit code, and the kit must survive it), correct controls (must pass),
# and the kit run over every plugin the project ships (globbed at test time).
set(_kit $<TARGET_FILE:hilorl-conformance>)
set(_dir "${CMAKE_BINARY_DIR}/conformance-plugins")
set(_expect "${CMAKE_CURRENT_SOURCE_DIR}/expect.sh")

# A broken plugin: built like a shipped one (one exported symbol) but outside the plugin folder.
function(_conformance_plugin name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEFINES" ${ARGN})
  hilorl_add_plugin(conf_${name} SOURCES ${ARG_SOURCES} NO_INSTALL)
  set_target_properties(conf_${name} PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${_dir}" OUTPUT_NAME "${name}")
  target_compile_definitions(conf_${name} PRIVATE ${ARG_DEFINES})
  target_link_libraries(conf_${name} PRIVATE m)
  add_dependencies(hilorl-conformance-test-plugins conf_${name})
endfunction()
add_custom_target(hilorl-conformance-test-plugins ALL)

# One C environment, one defect per build.
_conformance_plugin(env_ok SOURCES plugins/broken_env.c)
foreach(_d NAN_OBS NONDET_RESET CRASH_STEP HANG_STEP ACCEPTS_NAN NO_CLIP SHARED_STATE BAD_RESTORE NO_TRUNCATE OBS_BOUNDS INITIATION SHIPPED_ID
        RENDER RENDER_FLAG SAVE_FLAG)
  string(TOLOWER "${_d}" _n)
  _conformance_plugin(env_${_n} SOURCES plugins/broken_env.c DEFINES BROKEN_${_d})
endforeach()
# Not a defect: no capability flags, and the optional functions they cover left NULL.
_conformance_plugin(env_optional_null SOURCES plugins/broken_env.c DEFINES OPTIONAL_NULL)
# The same environment with a predicate generator made for its space (binds to nothing else).
_conformance_plugin(env_progress_ok SOURCES plugins/broken_env.c DEFINES WITH_PROGRESS_PREDICATES)
foreach(_d PRED_EDGE PRED_SOURCE)
  string(TOLOWER "${_d}" _n)
  _conformance_plugin(env_${_n} SOURCES plugins/broken_env.c DEFINES WITH_PROGRESS_PREDICATES BROKEN_${_d})
endforeach()
# Model components (C++ helper), one defect per build.
foreach(_d MODELS_OK PRED_RANGE PRED_BATCH POLICY_BAD_BLOB POLICY_BOUNDS PLANNER_WRONG_GRAD PLANNER_NO_ACCUM)
  string(TOLOWER "${_d}" _n)
  _conformance_plugin(${_n} SOURCES plugins/broken_models.cpp DEFINES ${_d})
endforeach()
_conformance_plugin(wrong_abi SOURCES plugins/wrong_abi.c)
_conformance_plugin(null_components SOURCES plugins/malformed_entry.c DEFINES NULL_COMPONENTS)
_conformance_plugin(null_api SOURCES plugins/malformed_entry.c DEFINES NULL_API)
# Leaks symbols: a plain module without hidden visibility or the version script.
add_library(conf_extra_exports MODULE plugins/extra_exports.c)
target_link_libraries(conf_extra_exports PRIVATE hilorl::abi)
set_target_properties(conf_extra_exports PROPERTIES PREFIX "" OUTPUT_NAME extra_exports LIBRARY_OUTPUT_DIRECTORY "${_dir}")
add_dependencies(hilorl-conformance-test-plugins conf_extra_exports)

# expect.sh KIT PLUGIN CHECK STATUS [--reason TEXT]... [kit args]: the kit reports STATUS for
# CHECK (with every TEXT in its reason) and exits non-zero (CHECK "-" and STATUS "pass": every
# check passes, warns or skips and the exit code is 0). REASON TEXT...: fixed strings.
function(conformance_expect name plugin check status)
  cmake_parse_arguments(ARG "" "" "REASON" ${ARGN})
  set(_reason)
  foreach(_r IN LISTS ARG_REASON)
    list(APPEND _reason --reason "${_r}")
  endforeach()
  add_test(NAME conformance_${name} COMMAND sh ${_expect} ${_kit} "${_dir}/${plugin}.so" ${check} ${status} ${_reason}
    ${ARG_UNPARSED_ARGUMENTS})
  set_tests_properties(conformance_${name} PROPERTIES LABELS conformance TIMEOUT 120)
endfunction()

conformance_expect(control_env env_ok - pass)
conformance_expect(control_models models_ok - pass)
conformance_expect(wrong_abi_major wrong_abi library.abi fail)
conformance_expect(extra_exports extra_exports library.exports fail)
conformance_expect(null_components_load null_components library.load fail REASON "component_count 3 but components is NULL")
conformance_expect(null_components null_components library.load_unload fail REASON "component_count is 3 but components is NULL")
conformance_expect(null_api_load null_api library.load fail REASON "component 0 has no id, create function or api table")
conformance_expect(null_api null_api library.load_unload fail REASON "component 0 (predicates.no_api): api table is NULL")
conformance_expect(nan_observation env_nan_obs env.values fail)
conformance_expect(obs_out_of_bounds env_obs_bounds env.values fail)
conformance_expect(nondeterministic_reset env_nondet_reset env.determinism fail)
conformance_expect(crash_in_step env_crash_step env.values crash)
conformance_expect(hang_in_step env_hang_step env.values timeout --timeout 1 --check env.spec --check env.values --check env.threads)
conformance_expect(nan_action_accepted env_accepts_nan env.actions fail)
conformance_expect(actions_not_clipped env_no_clip env.actions fail)
conformance_expect(shared_state env_shared_state env.isolation fail)
conformance_expect(bad_restore env_bad_restore env.save_restore fail)
conformance_expect(no_truncation env_no_truncate env.episode fail)
conformance_expect(shipped_id env_shipped_id library.descriptors fail
  REASON "component id 'env.highway' is already provided by " "/hilorl_highway.so on the plugin search path")
conformance_expect(control_optional_functions_null env_optional_null - pass)
conformance_expect(render_flag_without_function env_render_flag env.spec fail
  REASON "env.point_broken: declares HLR_ENV_CAN_RENDER but render_svg is NULL")
conformance_expect(save_flag_without_function env_save_flag env.spec fail
  REASON "env.point_broken: declares HLR_ENV_CAN_SAVE but save_state or restore_state is NULL")
conformance_expect(render_unsupported env_render env.render fail REASON "render_svg(NULL, 0) returned HLR_ERR_UNSUPPORTED")
conformance_expect(initiation_without_function env_initiation env.initiation fail)
conformance_expect(predicates_out_of_range pred_range predicates.range fail)
conformance_expect(control_env_predicates env_progress_ok - pass)
# 1.5 only on observations the environment produces (t exactly on an edge): found by rollouts.
conformance_expect(predicates_out_of_range_in_rollouts env_pred_edge predicates.range fail
  REASON "predicate 0 (t>=0.25) = 1.5, outside [0, 1]" "step 5 of an episode of env.point_broken" "t = 0.25")
conformance_expect(predicates_source_out_of_range env_pred_source predicates.describe fail
  REASON "predicate 0 (t>=0.25): source feature 3 >= observation dim 3")
conformance_expect(predicates_source_out_of_range_in_range env_pred_source predicates.range fail
  REASON "predicate 0 (t>=0.25): source feature 3 >= observation dim 3" "env.point_broken")
conformance_expect(predicates_batch_mismatch pred_batch predicates.batch fail)
conformance_expect(policy_bad_blob_check policy_bad_blob policy.bad_blobs fail)
conformance_expect(policy_out_of_bounds policy_bounds policy.bounds fail)
conformance_expect(planner_wrong_gradient planner_wrong_grad planner.gradient fail)
conformance_expect(planner_no_accumulation planner_no_accum planner.gradient fail)

# The reports: JUnit XML and a replay line for a failing randomised check.
add_test(NAME conformance_junit_report COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_reports.sh ${_kit} "${_dir}"
  "${CMAKE_CURRENT_BINARY_DIR}/reports")
set_tests_properties(conformance_junit_report PROPERTIES LABELS conformance TIMEOUT 120)

# --check names: a typo is a usage error listing the valid names, not an empty run that conforms.
add_test(NAME conformance_check_names COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_usage.sh ${_kit} "${_dir}")
set_tests_properties(conformance_check_names PROPERTIES LABELS conformance TIMEOUT 120)

# Every plugin the project ships (whatever is in the plugin folder when the test runs) passes,
# with several seeds: the fixed 1, 2, 3 and one drawn afresh on every run (printed in the test's
# output for replay), so the randomised checks keep exploring. One test per seed, so ctest -j
# runs them side by side.
foreach(_seed 1 2 3 random)
  add_test(NAME conformance_shipped_plugins_seed_${_seed} COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/run_shipped.sh ${_kit}
    "${HILORL_PLUGIN_OUTPUT_DIR}" "${CMAKE_CURRENT_BINARY_DIR}/shipped" ${_seed})
  set_tests_properties(conformance_shipped_plugins_seed_${_seed} PROPERTIES LABELS conformance TIMEOUT 600)
endforeach()

# The installed kit over the third-party example plugin: tests/foundation's install_and_third_party_plugin.
