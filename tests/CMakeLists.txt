# Each tests/<area>/ folder with a CMakeLists.txt joins the build.
file(GLOB _test_lists RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}" "${CMAKE_CURRENT_SOURCE_DIR}/*/CMakeLists.txt")
list(SORT _test_lists)
foreach(_list IN LISTS _test_lists)
  get_filename_component(_dir "${_list}" DIRECTORY)
  add_subdirectory("${_dir}")
endforeach()
