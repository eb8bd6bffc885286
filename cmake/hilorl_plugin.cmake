# hilorl_add_plugin(<target> SOURCES ... [LIBRARIES ...] [NO_INSTALL])
# A plugin is a MODULE library that exports exactly one symbol, hlr_plugin_entry:
# hidden visibility by default plus a linker version script that makes everything else local.
# This file is also installed, so third-party plugins build with the same function.
set(_HILORL_PLUGIN_CMAKE_DIR "${CMAKE_CURRENT_LIST_DIR}")

function(hilorl_add_plugin target)
  cmake_parse_arguments(ARG "NO_INSTALL" "" "SOURCES;LIBRARIES" ${ARGN})
  add_library(${target} MODULE ${ARG_SOURCES})
  set_target_properties(${target} PROPERTIES
    PREFIX ""
    C_VISIBILITY_PRESET hidden
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON)
  if(DEFINED HILORL_PLUGIN_OUTPUT_DIR)
    set_target_properties(${target} PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${HILORL_PLUGIN_OUTPUT_DIR}")
  endif()
  # The C++ helper where it is available (it brings the C headers); a C plugin needs only those.
  if(TARGET hilorl::sdk)
    target_link_libraries(${target} PRIVATE hilorl::sdk)
  elseif(TARGET hilorl::abi)
    target_link_libraries(${target} PRIVATE hilorl::abi)
  endif()
  target_link_libraries(${target} PRIVATE ${ARG_LIBRARIES})
  target_link_options(${target} PRIVATE
    "-Wl,--version-script=${_HILORL_PLUGIN_CMAKE_DIR}/hilorl_plugin.map" "-Wl,--no-undefined")
  if(NOT ARG_NO_INSTALL AND DEFINED HILORL_PLUGIN_SUBDIR)
    install(TARGETS ${target} LIBRARY DESTINATION "${HILORL_PLUGIN_SUBDIR}")
  endif()
endfunction()
