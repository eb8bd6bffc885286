# hilorl under mpirun: data-parallel training gives the numbers of one rank, the sweep's work
# queue the sweep of --jobs, a killed rank ends the job naming it, and a run resumes on another
# number of ranks. Only with the MPI build (and mpirun to start it).
# Slurm job arrays' slices (--shard) and their merge (--summarise) need no MPI.
add_test(NAME sweep_shards_summarise COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_mpi.sh shards $<TARGET_FILE:hilorl> none
                                             ${CMAKE_CURRENT_BINARY_DIR}/shards)
find_program(HILORL_MPIRUN NAMES mpirun mpiexec)
if(NOT TARGET hilorl_mpi OR NOT HILORL_MPIRUN)
  return()
endif()
foreach(_case waypoints highway sweep killed_rank)
  add_test(NAME mpi_${_case} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_mpi.sh ${_case} $<TARGET_FILE:hilorl> ${HILORL_MPIRUN}
                                     ${CMAKE_CURRENT_BINARY_DIR}/${_case})
  set_tests_properties(mpi_${_case} PROPERTIES TIMEOUT 300)
endforeach()
