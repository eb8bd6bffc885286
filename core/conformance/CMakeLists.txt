# hilorl-conformance: the plugin conformance kit (shipped and installed with the runtime).
# The model checks (and what they share) are a library of their own: libhilorl.so runs them in
# process on components a host registers itself (hilorl_runtime_check_component).
add_library(hilorl_conformance_models STATIC common.cpp checks_models.cpp in_process.cpp)
target_link_libraries(hilorl_conformance_models PUBLIC hilorl::core)
target_include_directories(hilorl_conformance_models PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
add_executable(hilorl-conformance main.cpp checks_library.cpp checks_env.cpp)
target_link_libraries(hilorl-conformance PRIVATE hilorl_conformance_models CLI11::CLI11 Threads::Threads ${CMAKE_DL_LIBS})
install(TARGETS hilorl-conformance RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
