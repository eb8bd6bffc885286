include(GoogleTest)
add_library(hilorl_report_fixture STATIC fixture.cpp)
target_link_libraries(hilorl_report_fixture PUBLIC hilorl::core)

add_executable(test_report test_report.cpp)
target_link_libraries(test_report PRIVATE hilorl_report_fixture GTest::gtest_main)
add_dependencies(test_report hilorl_testenvs hilorl_predicates_interval hilorl_planner_dlm hilorl_policy_ddpg)
gtest_discover_tests(test_report PROPERTIES TIMEOUT 60)

# The fixture report, written for the HTML and browser checks.
add_executable(report_make_fixture make_fixture.cpp)
target_link_libraries(report_make_fixture PRIVATE hilorl_report_fixture)

find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  set(_report_python ${Python3_EXECUTABLE})
else()
  set(_report_python python3)  # fails loudly at test time rather than skipping
endif()
add_test(NAME report.html_well_formed
         COMMAND sh -c "\"$1\" \"$2\" >/dev/null && \"$3\" \"$4\" \"$2/report.html\"" check
                 $<TARGET_FILE:report_make_fixture> ${CMAKE_CURRENT_BINARY_DIR}/html_fixture
                 ${_report_python} ${CMAKE_CURRENT_SOURCE_DIR}/check_html.py)
set_tests_properties(report.html_well_formed PROPERTIES TIMEOUT 30)
add_test(NAME report.chromium_renders
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_chromium.sh $<TARGET_FILE:report_make_fixture>
                 ${CMAKE_CURRENT_BINARY_DIR}/chromium_check)
set_tests_properties(report.chromium_renders PROPERTIES TIMEOUT 60)
