# The installed package: find_package(hilorl) gives hilorl::abi (the C plugin headers),
# hilorl::sdk (the C++ plugin helper, when nlohmann-json is found), hilorl::hilorl (libhilorl.so)
# and hilorl_add_plugin(); pkg-config gives hilorl.
include(CMakePackageConfigHelpers)
set(HILORL_CMAKE_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/hilorl")
install(EXPORT hilorlTargets NAMESPACE hilorl:: DESTINATION "${HILORL_CMAKE_DIR}")
install(EXPORT hilorlSdkTargets NAMESPACE hilorl:: DESTINATION "${HILORL_CMAKE_DIR}")
configure_package_config_file("${CMAKE_SOURCE_DIR}/cmake/hilorlConfig.cmake.in"
  "${CMAKE_BINARY_DIR}/hilorlConfig.cmake" INSTALL_DESTINATION "${HILORL_CMAKE_DIR}")
write_basic_package_version_file("${CMAKE_BINARY_DIR}/hilorlConfigVersion.cmake"
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES "${CMAKE_BINARY_DIR}/hilorlConfig.cmake" "${CMAKE_BINARY_DIR}/hilorlConfigVersion.cmake"
  "${CMAKE_SOURCE_DIR}/cmake/hilorl_plugin.cmake" "${CMAKE_SOURCE_DIR}/cmake/hilorl_plugin.map"
  DESTINATION "${HILORL_CMAKE_DIR}")
configure_file("${CMAKE_SOURCE_DIR}/cmake/hilorl.pc.in" "${CMAKE_BINARY_DIR}/hilorl.pc" @ONLY)
install(FILES "${CMAKE_BINARY_DIR}/hilorl.pc" DESTINATION "${CMAKE_INSTALL_LIBDIR}/pkgconfig")
# The author's references: the config keys, the kit's checks, the ABI guide.
install(FILES "${CMAKE_SOURCE_DIR}/docs/config.md" "${CMAKE_SOURCE_DIR}/docs/conformance.md" "${CMAKE_SOURCE_DIR}/docs/abi.md"
  DESTINATION "${CMAKE_INSTALL_DOCDIR}")
