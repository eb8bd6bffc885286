# libhilorl.so: the embedding API. Exports only the hilorl_* functions.
add_library(hilorl_shared SHARED src/hilorl.cpp)
set_target_properties(hilorl_shared PROPERTIES
  EXPORT_NAME hilorl
  OUTPUT_NAME hilorl
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
  C_VISIBILITY_PRESET hidden CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(hilorl_shared PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_definitions(hilorl_shared PRIVATE HILORL_BUILDING_LIBRARY HILORL_VERSION="${PROJECT_VERSION}")
target_link_libraries(hilorl_shared PUBLIC hilorl::abi PRIVATE hilorl::core hilorl_conformance_models)
target_link_options(hilorl_shared PRIVATE "-Wl,--exclude-libs,ALL")
add_library(hilorl::hilorl ALIAS hilorl_shared)
install(TARGETS hilorl_shared EXPORT hilorlTargets LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES include/hilorl/hilorl.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/hilorl)
