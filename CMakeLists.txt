cmake_minimum_required(VERSION 3.25)
project(hilorl VERSION 0.1.0 LANGUAGES C CXX)

# One build for the whole product. Folder = layer: abi (the contract), core (the runtime),
# plugins and envs (loaded only through dlopen), bindings_c (the embedding API), bindings_python
# (the Python package over it).
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(HILORL_WERROR "Treat warnings as errors" OFF)
option(HILORL_BUILD_TESTS "Build the tests" ON)
option(HILORL_BUILD_BENCHMARKS "Build the benchmarks" ON)
# Off: the build runs on any x86-64 (the compiler's default target, plain x86-64 with SSE2); the
# hot kernels are also compiled for AVX2+FMA and AVX-512 and chosen at run time
# (cmake/hilorl_dispatch.cmake). On: everything for the host CPU only, no run-time choice.
option(HILORL_NATIVE "Compile for the host CPU only (-march=native); the binaries need this CPU" OFF)
set(HILORL_SANITIZE "" CACHE STRING
    "Sanitizers for everything built, a list such as address,undefined (-fsanitize=...); empty: none")
option(HILORL_FUZZ "Build the libFuzzer targets in tests/fuzz (needs clang as the compiler)" OFF)
# On: the Python package (bindings_python) when Python 3's development files and pybind11 are
# found; without them the rest builds as before.
option(HILORL_PYTHON "Build the Python package when python3-dev and pybind11 are found" ON)
# On, and MPI found (Debian: libopenmpi-dev): the hilorl command line runs its ranks under
# mpirun / srun (core/src/mpi_cluster.cpp); the core library and libhilorl.so stay MPI-free.
option(HILORL_MPI "Build the hilorl command line with MPI when an MPI is installed" ON)

include(GNUInstallDirs)
# Build tree mirrors the install tree, so the binary finds its plugins the same way in both.
set(HILORL_PLUGIN_SUBDIR "${CMAKE_INSTALL_LIBDIR}/hilorl/plugins")
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_BINDIR}")
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}")
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/archive")
set(HILORL_PLUGIN_OUTPUT_DIR "${CMAKE_BINARY_DIR}/${HILORL_PLUGIN_SUBDIR}")

add_compile_options(-Wall -Wextra)
# GCC 12 reports false -Wrestrict / -Wstringop-overflow positives inside inlined std::string and
# std::vector code (GCC bugs 105329, 106199).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-Wno-restrict> $<$<COMPILE_LANGUAGE:CXX>:-Wno-stringop-overflow>)
endif()
if(HILORL_WERROR)
  add_compile_options(-Werror)
endif()
if(HILORL_NATIVE)
  add_compile_options(-march=native)
endif()
if(HILORL_SANITIZE)
  # Compile and link flags for every target, executables, libhilorl.so and the plugins alike: a
  # plugin links the shared sanitizer runtime that the executable loading it already has.
  # Findings end the process (no recovery), so a test with one fails.
  string(REPLACE ";" "," _sanitize "${HILORL_SANITIZE}")
  add_compile_options(-fsanitize=${_sanitize} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${_sanitize})
endif()
if(HILORL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "HILORL_FUZZ needs clang (libFuzzer): configure with CC=clang CXX=clang++")
  endif()
  # Coverage feedback from all the code under test; only the fuzz targets link libFuzzer itself.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Bullet REQUIRED)                    # module mode: FindBullet
find_package(PkgConfig REQUIRED)
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode)
find_package(fcl REQUIRED)                       # target: fcl
if(HILORL_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
endif()
if(HILORL_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

if(HILORL_MPI)
  find_package(MPI COMPONENTS C)
  if(MPI_C_FOUND)
    message(STATUS "hilorl: MPI ${MPI_C_VERSION} found: mpirun -np N hilorl train / sweep")
  else()
    message(STATUS "hilorl: no MPI found: the command line runs on one machine (install libopenmpi-dev for MPI)")
  endif()
endif()

include(cmake/hilorl_plugin.cmake)
include(cmake/hilorl_dispatch.cmake)

add_subdirectory(abi)
add_subdirectory(core)
# Every plugin and environment folder with a CMakeLists.txt joins the build.
file(GLOB _component_lists RELATIVE "${CMAKE_SOURCE_DIR}"
     "${CMAKE_SOURCE_DIR}/plugins/*/CMakeLists.txt" "${CMAKE_SOURCE_DIR}/envs/*/CMakeLists.txt")
list(SORT _component_lists)
foreach(_list IN LISTS _component_lists)
  get_filename_component(_dir "${_list}" DIRECTORY)
  add_subdirectory("${_dir}")
endforeach()
add_subdirectory(bindings_c)
set(HILORL_PYTHON_BUILT OFF)
if(HILORL_PYTHON)
  add_subdirectory(bindings_python)
endif()
add_subdirectory(examples)
if(HILORL_BUILD_TESTS)
  add_subdirectory(tests)
endif()

include(cmake/hilorl_install.cmake)
