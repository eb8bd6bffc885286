# Fuzz targets (see README "Fuzzing"). Each target builds twice:
#   fuzz_<name>_replay (every build): runs the target over its committed corpus under ctest, so
#     in the sanitizer build too, without libFuzzer (GCC has none);
#   fuzz_<name> (HILORL_FUZZ=ON, clang): the libFuzzer executable that finds new inputs.
set(_corpus "${CMAKE_CURRENT_SOURCE_DIR}/corpus")
foreach(_t config checkpoint plugin_entry)
  add_executable(fuzz_${_t}_replay fuzz_${_t}.cpp replay_main.cpp)
  target_link_libraries(fuzz_${_t}_replay PRIVATE hilorl::core)
  add_test(NAME fuzz_corpus_${_t} COMMAND fuzz_${_t}_replay "${_corpus}/${_t}")
  set_tests_properties(fuzz_corpus_${_t} PROPERTIES LABELS fuzz PASS_REGULAR_EXPRESSION "replayed [1-9][0-9]* inputs")
  if(HILORL_FUZZ)
    add_executable(fuzz_${_t} fuzz_${_t}.cpp)
    target_link_libraries(fuzz_${_t} PRIVATE hilorl::core)
    target_link_options(fuzz_${_t} PRIVATE -fsanitize=fuzzer)
  endif()
endforeach()
