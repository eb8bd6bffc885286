# The contract: C headers only, no symbol of its own and no dependency (hilorl::abi).
add_library(hilorl_abi INTERFACE)
add_library(hilorl::abi ALIAS hilorl_abi)
target_include_directories(hilorl_abi INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
install(DIRECTORY include/hilorl DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set_target_properties(hilorl_abi PROPERTIES EXPORT_NAME abi)
install(TARGETS hilorl_abi EXPORT hilorlTargets)

# The C++ plugin helper (hilorl/cpp/*.hpp) on top, which uses nlohmann-json (header-only): its
# own export set, so that C consumers of the installed package need no nlohmann-json.
add_library(hilorl_sdk INTERFACE)
add_library(hilorl::sdk ALIAS hilorl_sdk)
target_link_libraries(hilorl_sdk INTERFACE hilorl_abi nlohmann_json::nlohmann_json)
set_target_properties(hilorl_sdk PROPERTIES EXPORT_NAME sdk)
install(TARGETS hilorl_sdk EXPORT hilorlSdkTargets)
