# hilorl::nn — a static, ABI-free neural-network module (Eigen). Plugins and the core link it.
# Its kernels (src/kernels.cpp) are compiled once per CPU target and chosen at start-up.
add_library(hilorl_nn_usage INTERFACE)
target_include_directories(hilorl_nn_usage INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hilorl_nn_usage INTERFACE Eigen3::Eigen hilorl::sdk hilorl::cpu)
# Every buffer Eigen allocates is 64-byte aligned, whatever the target of the code that allocates
# it: the AVX-512 kernels may then assume it, and element-wise loops split a buffer into
# scalar head and vector body at the same place in every build (no dependence on malloc).
target_compile_definitions(hilorl_nn_usage INTERFACE EIGEN_MAX_ALIGN_BYTES=64)
target_compile_features(hilorl_nn_usage INTERFACE cxx_std_20)

add_library(hilorl_nn STATIC src/nn.cpp)
add_library(hilorl::nn ALIAS hilorl_nn)
target_link_libraries(hilorl_nn PUBLIC hilorl_nn_usage)
hilorl_add_kernels(hilorl_nn SOURCES src/kernels.cpp LIBRARIES hilorl_nn_usage)
# GCC 12 warns inside its own AVX-512 intrinsics when Eigen uses them; not our code.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(src/kernels.cpp PROPERTIES COMPILE_OPTIONS "-Wno-maybe-uninitialized")
endif()
