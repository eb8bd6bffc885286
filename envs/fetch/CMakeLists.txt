# Fetch pick-and-place: one task implementation (static library) over a small physics interface,
# two engine backends, two plugins.
add_library(hilorl_fetch_task STATIC src/task.cpp src/fetch_env.cpp)
target_include_directories(hilorl_fetch_task PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hilorl_fetch_task PUBLIC hilorl::sdk)
set_target_properties(hilorl_fetch_task PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)

add_library(hilorl_fetch_bullet_physics STATIC src/bullet_physics.cpp)
target_include_directories(hilorl_fetch_bullet_physics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(hilorl_fetch_bullet_physics SYSTEM PRIVATE ${BULLET_INCLUDE_DIRS})
target_link_libraries(hilorl_fetch_bullet_physics PUBLIC ${BULLET_LIBRARIES})
set_target_properties(hilorl_fetch_bullet_physics PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)

add_library(hilorl_fetch_ode_physics STATIC src/ode_physics.cpp)
target_include_directories(hilorl_fetch_ode_physics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hilorl_fetch_ode_physics PUBLIC PkgConfig::ODE)
set_target_properties(hilorl_fetch_ode_physics PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)

hilorl_add_plugin(hilorl_fetch_bullet SOURCES src/bullet_plugin.cpp
                  LIBRARIES hilorl_fetch_task hilorl_fetch_bullet_physics)
hilorl_add_plugin(hilorl_fetch_ode SOURCES src/ode_plugin.cpp
                  LIBRARIES hilorl_fetch_task hilorl_fetch_ode_physics)

if(HILORL_BUILD_BENCHMARKS)
  add_executable(hilorl_fetch_bench bench/fetch_bench.cpp)
  target_link_libraries(hilorl_fetch_bench PRIVATE hilorl_fetch_task hilorl_fetch_bullet_physics
                        hilorl_fetch_ode_physics benchmark::benchmark)
endif()
