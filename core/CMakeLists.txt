add_subdirectory(cpu)
if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/nn/CMakeLists.txt")
  add_subdirectory(nn)
endif()

# Where plugins live relative to the binary (bin/) and to libhilorl.so (lib/), in both the
# build tree and the install tree (they share the layout).
file(RELATIVE_PATH HILORL_BIN_TO_PLUGINS "/prefix/${CMAKE_INSTALL_BINDIR}" "/prefix/${HILORL_PLUGIN_SUBDIR}")
file(RELATIVE_PATH HILORL_LIB_TO_PLUGINS "/prefix/${CMAKE_INSTALL_LIBDIR}" "/prefix/${HILORL_PLUGIN_SUBDIR}")

add_library(hilorl_core STATIC
  src/registry.cpp
  src/host_config.cpp
  src/components.cpp
  src/plugin_calls.cpp
  src/rollout.cpp
  src/run_config.cpp
  src/episode_loop.cpp
  src/hierarchy.cpp
  src/volley.cpp
  src/ppo.cpp
  src/checkpoint.cpp
  src/trainer.cpp
  src/pretrain.cpp
  src/planner_stage.cpp
  src/evaluation.cpp
  src/selection.cpp
  src/sweep.cpp
  src/hopcroft.cpp
  src/automaton.cpp
  src/automaton_file.cpp
  src/decision_list.cpp
  src/report.cpp
  src/describe.cpp
  src/cluster.cpp)
add_library(hilorl::core ALIAS hilorl_core)
target_include_directories(hilorl_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(hilorl_core PRIVATE
  HILORL_BIN_TO_PLUGINS="${HILORL_BIN_TO_PLUGINS}" HILORL_LIB_TO_PLUGINS="${HILORL_LIB_TO_PLUGINS}")
target_link_libraries(hilorl_core PUBLIC hilorl::nn hilorl::sdk Threads::Threads ${CMAKE_DL_LIBS})

# MPI only for the command line, behind the Cluster interface (cluster.hpp).
if(HILORL_MPI AND MPI_C_FOUND)
  add_library(hilorl_mpi STATIC src/mpi_cluster.cpp)
  target_link_libraries(hilorl_mpi PUBLIC hilorl::core MPI::MPI_C)
  target_compile_definitions(hilorl_mpi PUBLIC HILORL_WITH_MPI=1)
endif()

add_subdirectory(cli)
if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/conformance/CMakeLists.txt")
  add_subdirectory(conformance)
endif()
