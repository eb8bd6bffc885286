if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/nn/CMakeLists.txt")
  add_subdirectory(nn)
endif()
