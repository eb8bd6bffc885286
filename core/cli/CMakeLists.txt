add_executable(hilorl main.cpp cmd_plugins.cpp cmd_rollout.cpp cmd_run.cpp cmd_train.cpp cmd_automaton.cpp cmd_report.cpp cmd_sweep.cpp cmd_chain.cpp cmd_describe.cpp)
target_link_libraries(hilorl PRIVATE hilorl::core CLI11::CLI11)
target_compile_definitions(hilorl PRIVATE HILORL_VERSION="${PROJECT_VERSION}")
install(TARGETS hilorl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
