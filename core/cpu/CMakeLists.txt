# hilorl::cpu — run-time selection of CPU-specific kernels (header-only).
add_library(hilorl_cpu INTERFACE)
add_library(hilorl::cpu ALIAS hilorl_cpu)
target_include_directories(hilorl_cpu INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
if(NOT HILORL_NATIVE)
  target_compile_definitions(hilorl_cpu INTERFACE HILORL_DISPATCH=1)
endif()
