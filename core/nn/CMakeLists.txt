# hilorl::nn — a static, ABI-free neural-network module (Eigen). Plugins and the core link it.
add_library(hilorl_nn STATIC src/nn.cpp)
add_library(hilorl::nn ALIAS hilorl_nn)
target_include_directories(hilorl_nn PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hilorl_nn PUBLIC Eigen3::Eigen hilorl::abi)
target_compile_features(hilorl_nn PUBLIC cxx_std_20)
# GCC 12 warns inside its own AVX-512 intrinsics when Eigen uses them; not our code.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(src/nn.cpp PROPERTIES COMPILE_OPTIONS "-Wno-maybe-uninitialized")
endif()
