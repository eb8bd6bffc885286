# hilorl-conformance: the plugin conformance kit (shipped and installed with the runtime).
add_executable(hilorl-conformance main.cpp common.cpp checks_library.cpp checks_env.cpp checks_models.cpp)
target_link_libraries(hilorl-conformance PRIVATE hilorl::core CLI11::CLI11 Threads::Threads ${CMAKE_DL_LIBS})
install(TARGETS hilorl-conformance RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
