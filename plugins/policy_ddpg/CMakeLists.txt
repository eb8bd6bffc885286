# policy.ddpg: the learner as a static engine (shared by the plugin, its tests and benchmark)
# and the plugin itself.
add_library(hilorl_ddpg_engine STATIC ddpg.cpp)
target_include_directories(hilorl_ddpg_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hilorl_ddpg_engine PUBLIC hilorl::nn)
set_target_properties(hilorl_ddpg_engine PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)

hilorl_add_plugin(hilorl_policy_ddpg SOURCES plugin.cpp LIBRARIES hilorl_ddpg_engine)

if(HILORL_BUILD_BENCHMARKS)
  add_executable(bench_ddpg bench/bench_ddpg.cpp)
  target_link_libraries(bench_ddpg PRIVATE hilorl_ddpg_engine benchmark::benchmark)
endif()
