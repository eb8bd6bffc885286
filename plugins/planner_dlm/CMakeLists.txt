# planner.dlm: the Differentiable Logic Machine planner. The model is a static library so the
# tests and the benchmark can drive it directly (input gradients, layout).
# Its row loops (dlm_kernels.cpp) are compiled once per CPU target and chosen at start-up.
add_library(hilorl_dlm_model STATIC dlm_model.cpp explain.cpp)
target_include_directories(hilorl_dlm_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hilorl_dlm_model PUBLIC hilorl::cpu)
# omp simd: vectorised reductions in the row kernels without -ffast-math (no OpenMP runtime).
hilorl_add_kernels(hilorl_dlm_model SOURCES dlm_kernels.cpp LIBRARIES hilorl::cpu OPTIONS -fopenmp-simd)
set_target_properties(hilorl_dlm_model PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)

hilorl_add_plugin(hilorl_planner_dlm SOURCES plugin.cpp LIBRARIES hilorl_dlm_model)

if(HILORL_BUILD_BENCHMARKS)
  add_executable(bench_planner_dlm bench/bench_dlm.cpp)
  target_link_libraries(bench_planner_dlm PRIVATE hilorl_dlm_model hilorl::nn benchmark::benchmark)
endif()
