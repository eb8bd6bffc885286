# The highway simulation (a plain static library, no ABI types) and its plugin env.highway.
add_library(hilorl_highway_sim STATIC
  src/highway_sim.cpp src/observation.cpp src/skills.cpp src/state.cpp src/render.cpp src/collision.cpp)
target_include_directories(hilorl_highway_sim PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/src")
target_link_libraries(hilorl_highway_sim PUBLIC fcl hilorl::cpu)
set_target_properties(hilorl_highway_sim PROPERTIES POSITION_INDEPENDENT_CODE ON)
# We never read errno: let sqrt inline and sin / cos pairs fuse (results are unchanged).
target_compile_options(hilorl_highway_sim PRIVATE -fno-math-errno)
# The kinematics stage of a frame (the loop over the cars) is compiled once per CPU target.
hilorl_add_kernels(hilorl_highway_sim SOURCES src/kinematics.cpp LIBRARIES hilorl::cpu OPTIONS -fno-math-errno)
# FCL's classes hold fixed-size Eigen members. Debian builds libfcl for generic x86-64 (16-byte
# Eigen alignment); with -march=native (AVX) Eigen would align them to 32 bytes and our view of
# fcl::CollisionObject would no longer match the library's. Pin the alignment to the library's.
set_source_files_properties(src/collision.cpp PROPERTIES
  COMPILE_DEFINITIONS "EIGEN_MAX_ALIGN_BYTES=16;EIGEN_MAX_STATIC_ALIGN_BYTES=16")

hilorl_add_plugin(hilorl_highway SOURCES src/plugin.cpp LIBRARIES hilorl_highway_sim nlohmann_json::nlohmann_json)

if(HILORL_BUILD_BENCHMARKS)
  add_executable(bench_highway bench/bench_highway.cpp)
  target_link_libraries(bench_highway PRIVATE hilorl_highway_sim benchmark::benchmark)
endif()
