# The templates of `hilorl new-plugin`, embedded into the binary as a generated header.
file(GLOB NEW_PLUGIN_TEMPLATES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/new_plugin/*.in")
add_custom_command(OUTPUT "${CMAKE_CURRENT_BINARY_DIR}/new_plugin_templates.hpp"
  COMMAND ${CMAKE_COMMAND} "-DDIR=${CMAKE_CURRENT_SOURCE_DIR}/new_plugin"
          "-DOUT=${CMAKE_CURRENT_BINARY_DIR}/new_plugin_templates.hpp" -P "${CMAKE_CURRENT_SOURCE_DIR}/new_plugin/embed.cmake"
  DEPENDS ${NEW_PLUGIN_TEMPLATES} "${CMAKE_CURRENT_SOURCE_DIR}/new_plugin/embed.cmake" VERBATIM)

add_executable(hilorl main.cpp cmd_plugins.cpp cmd_rollout.cpp cmd_run.cpp cmd_train.cpp cmd_automaton.cpp cmd_report.cpp cmd_sweep.cpp cmd_chain.cpp cmd_describe.cpp
  cmd_new_plugin.cpp "${CMAKE_CURRENT_BINARY_DIR}/new_plugin_templates.hpp")
target_include_directories(hilorl PRIVATE "${CMAKE_CURRENT_BINARY_DIR}")
target_link_libraries(hilorl PRIVATE hilorl::core CLI11::CLI11)
if(TARGET hilorl_mpi)
  target_link_libraries(hilorl PRIVATE hilorl_mpi)
endif()
target_compile_definitions(hilorl PRIVATE HILORL_VERSION="${PROJECT_VERSION}")
install(TARGETS hilorl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
