# hilorl_add_kernels(<target> SOURCES ... [LIBRARIES ...] [OPTIONS ...])
# Compiles the kernel sources once per CPU target and adds the objects to <target> (see
# core/cpu/include/hilorl/cpu/dispatch.hpp for the run-time side). Each compilation sees
# HILORL_TARGET=<target name>, which names the namespace of its table `kernels`. LIBRARIES give
# the usage requirements (include directories, definitions) the sources need; OPTIONS, more
# compile options.
#
# The same inline functions (Eigen's templates, the standard library's, our own helpers) are
# compiled into every target's object, with different instructions. Left as they are, they are
# weak COMDAT symbols and the linker would keep one copy for the whole library: baseline code
# could end up calling the AVX-512 copy. So each target's object is partially linked with its
# COMDAT groups resolved (ld -r --force-group-allocation) and every symbol but its table made
# local (objcopy --keep-global-symbol): nothing in it can be merged with, or called from, code
# outside. Its code goes into a section of its own, hilorl_<target>, so tests/portable can check
# that no other section holds an instruction beyond plain x86-64.
set(HILORL_CPU_TARGETS baseline)
if(NOT HILORL_NATIVE)
  list(APPEND HILORL_CPU_TARGETS avx2 avx512)
endif()
set(HILORL_CPU_FLAGS_baseline "")
set(HILORL_CPU_FLAGS_avx2 -march=x86-64-v3)
# GCC may otherwise keep 256-bit vectors for loops it vectorises itself; Eigen uses 512 anyway.
set(HILORL_CPU_FLAGS_avx512 -march=x86-64-v4 -mprefer-vector-width=512)

function(hilorl_add_kernels target)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBRARIES;OPTIONS" ${ARGN})
  foreach(isa IN LISTS HILORL_CPU_TARGETS)
    set(obj ${target}_kernels_${isa})
    add_library(${obj} OBJECT ${ARG_SOURCES})
    target_link_libraries(${obj} PRIVATE hilorl::cpu ${ARG_LIBRARIES})
    target_compile_definitions(${obj} PRIVATE HILORL_TARGET=${isa})
    # -fno-gnu-unique: the statics of inline functions become weak symbols, which objcopy can
    # make local like the rest (it leaves GNU-unique ones global).
    target_compile_options(${obj} PRIVATE ${HILORL_CPU_FLAGS_${isa}} -fno-gnu-unique ${ARG_OPTIONS})
    set(script "${CMAKE_CURRENT_BINARY_DIR}/${obj}.ld")
    file(WRITE "${script}" "SECTIONS { hilorl_${isa} : { *(.text .text.*) } }\n")
    string(LENGTH "${isa}" len)
    set(out "${CMAKE_CURRENT_BINARY_DIR}/${obj}.o")
    add_custom_command(OUTPUT "${out}"
      COMMAND "${CMAKE_LINKER}" -r --force-group-allocation -T "${script}" -o "${out}.tmp" $<TARGET_OBJECTS:${obj}>
      COMMAND "${CMAKE_OBJCOPY}" --wildcard "--keep-global-symbol=_ZN*${len}${isa}7kernelsE" "${out}.tmp" "${out}"
      DEPENDS ${obj} $<TARGET_OBJECTS:${obj}> "${script}"
      COMMENT "Localising the ${isa} kernels of ${target}"
      COMMAND_EXPAND_LISTS VERBATIM)
    set_source_files_properties("${out}" PROPERTIES EXTERNAL_OBJECT TRUE GENERATED TRUE)
    target_sources(${target} PRIVATE "${out}")
    set_property(GLOBAL APPEND PROPERTY HILORL_KERNEL_OBJECTS "${out}")
  endforeach()
endfunction()
