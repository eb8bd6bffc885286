# The Python package `hilorl`: the compiled module _hilorl (pybind11, over libhilorl.so) and the
# pure-Python part, laid out in <build>/python/hilorl so that PYTHONPATH=<build>/python imports
# it from the build tree; `cmake --install` and `pip install bindings_python/` install it.
# The interpreter: the system's /usr/bin/python3 when there is one (Debian's numpy, pytest and
# pybind11 are installed for it), else the first python3 found; -DPython3_EXECUTABLE=... chooses.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
if(Python3_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "hilorl: the Python package is not built (needs python3-dev and pybind11-dev)")
  set(HILORL_PYTHON_BUILT OFF PARENT_SCOPE)
  return()
endif()
message(STATUS "hilorl: the Python package is built for ${Python3_EXECUTABLE} (${Python3_VERSION})")
set(HILORL_PYTHON_BUILT ON PARENT_SCOPE)
set(HILORL_PYTHON_EXECUTABLE "${Python3_EXECUTABLE}" PARENT_SCOPE)
set(HILORL_PYTHON_DIR "${CMAKE_BINARY_DIR}/python" PARENT_SCOPE)

# NO_EXTRAS: no LTO (it only slows the build; the time is spent in the runtime, not here).
pybind11_add_module(hilorl_python MODULE NO_EXTRAS src/module.cpp)
target_link_libraries(hilorl_python PRIVATE hilorl::hilorl)
# $ORIGIN/lib: the pip package (hilorl/lib/libhilorl.so); $ORIGIN/../../lib: the build tree;
# $ORIGIN/../../..: the installed prefix (<prefix>/lib/python3/dist-packages/hilorl).
set_target_properties(hilorl_python PROPERTIES
  OUTPUT_NAME _hilorl
  LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/python/hilorl"
  BUILD_RPATH "\$ORIGIN/lib;\$ORIGIN/../../${CMAKE_INSTALL_LIBDIR}"
  INSTALL_RPATH "\$ORIGIN/lib;\$ORIGIN/../../..")

file(GLOB _py_sources RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}" CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/hilorl/*.py")
foreach(_f IN LISTS _py_sources)
  configure_file("${_f}" "${CMAKE_BINARY_DIR}/python/${_f}" COPYONLY)
endforeach()

set(_site "${CMAKE_INSTALL_LIBDIR}/python3/dist-packages")
install(TARGETS hilorl_python LIBRARY DESTINATION "${_site}/hilorl")
install(DIRECTORY hilorl/ DESTINATION "${_site}/hilorl" FILES_MATCHING PATTERN "*.py")

if(HILORL_BUILD_TESTS)
  # The pytest suites, one ctest each, on the package in the build tree.
  foreach(_suite env vector training)
    add_test(NAME python_${_suite}
      COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider "${CMAKE_CURRENT_SOURCE_DIR}/tests/test_${_suite}.py")
    set_tests_properties(python_${_suite} PROPERTIES TIMEOUT 300
      ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python:${CMAKE_CURRENT_SOURCE_DIR}/tests;HILORL_CLI=$<TARGET_FILE:hilorl>;PYTHONDONTWRITEBYTECODE=1")
  endforeach()
  # The examples, as the README shows them.
  set(_py_env "PYTHONPATH=${CMAKE_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1")
  add_test(NAME python_example_train_evaluate
    COMMAND ${Python3_EXECUTABLE} "${CMAKE_SOURCE_DIR}/examples/python/train_evaluate.py" "${CMAKE_CURRENT_BINARY_DIR}/example-run")
  set_tests_properties(python_example_train_evaluate PROPERTIES ENVIRONMENT "${_py_env}" TIMEOUT 300
    PASS_REGULAR_EXPRESSION "held-out success: .*automaton: [0-9]+ states.*report: .*report.html")
  add_test(NAME python_example_highway_vector COMMAND ${Python3_EXECUTABLE} "${CMAKE_SOURCE_DIR}/examples/python/highway_vector.py" 5)
  set_tests_properties(python_example_highway_vector PROPERTIES ENVIRONMENT "${_py_env}" TIMEOUT 300
    PASS_REGULAR_EXPRESSION "iteration 4: mean return")
  add_test(NAME python_pip_install COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/tests/check_pip_install.sh" ${Python3_EXECUTABLE}
    "${CMAKE_SOURCE_DIR}" "${CMAKE_BINARY_DIR}" "${CMAKE_CURRENT_BINARY_DIR}/pip-install")
  set_tests_properties(python_pip_install PROPERTIES TIMEOUT 300 PASS_REGULAR_EXPRESSION "installed: .* plugin files")
endif()
