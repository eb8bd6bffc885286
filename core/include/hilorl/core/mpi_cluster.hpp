// MPI for hilorl's command line (built when CMake finds MPI; HILORL_WITH_MPI is then defined).
#pragma once

namespace hilorl::mpi {

// Under a process manager (mpirun, srun), initialises MPI and installs MPI_COMM_WORLD as the
// process's Cluster; run alone, does nothing.
void start(int* argc, char*** argv);
// MPI_Finalize after a normal end.
void finish();
// Ends every rank of the job (after an error on this one); returns only without MPI.
void abort(int code);

}  // namespace hilorl::mpi
