# The contract: headers only, no symbol of its own.
add_library(hilorl_abi INTERFACE)
add_library(hilorl::abi ALIAS hilorl_abi)
target_include_directories(hilorl_abi INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# The C++ helper uses nlohmann-json (header-only).
target_link_libraries(hilorl_abi INTERFACE nlohmann_json::nlohmann_json)
install(DIRECTORY include/hilorl DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set_target_properties(hilorl_abi PROPERTIES EXPORT_NAME abi)
install(TARGETS hilorl_abi EXPORT hilorlTargets)
