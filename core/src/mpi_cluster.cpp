// The ranks of MPI_COMM_WORLD as the core's Cluster (cluster.hpp): compiled only when CMake finds
// MPI, linked only into the hilorl command line.
#include "hilorl/core/mpi_cluster.hpp"

// MPI's C interface only (OpenMPI's and MPICH's headers otherwise pull in the deprecated C++ one).
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>

#include <cstdio>
#include <cstdlib>
#include <limits>

#include "hilorl/core/cluster.hpp"
#include "hilorl/core/error.hpp"

namespace hilorl::mpi {

namespace {

constexpr int kTag = 7;

class World : public Cluster {
 public:
  World() {
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
    // Errors come back as codes, and become exceptions naming this rank and the call.
    MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN);
  }
  int rank() const override { return rank_; }
  int size() const override { return size_; }

  std::vector<std::vector<uint8_t>> allgather(const std::vector<uint8_t>& mine) override {
    if (mine.size() > static_cast<size_t>(std::numeric_limits<int>::max()))
      throw Error(rank_name(*this) + ": " + std::to_string(mine.size()) + " bytes are more than one MPI message holds");
    int n = static_cast<int>(mine.size());
    std::vector<int> counts(size_), offsets(size_);
    check(MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD), "MPI_Allgather");
    long long total = 0;
    for (int r = 0; r < size_; ++r) offsets[r] = static_cast<int>(total), total += counts[r];
    if (total > std::numeric_limits<int>::max()) throw Error(rank_name(*this) + ": the ranks' bytes exceed one MPI message");
    std::vector<uint8_t> all(static_cast<size_t>(total));
    check(MPI_Allgatherv(mine.data(), n, MPI_BYTE, all.data(), counts.data(), offsets.data(), MPI_BYTE, MPI_COMM_WORLD),
          "MPI_Allgatherv");
    std::vector<std::vector<uint8_t>> out(size_);
    for (int r = 0; r < size_; ++r) out[r].assign(all.begin() + offsets[r], all.begin() + offsets[r] + counts[r]);
    return out;
  }

  void send(int to, const std::vector<uint8_t>& bytes) override {
    check(MPI_Send(bytes.data(), static_cast<int>(bytes.size()), MPI_BYTE, to, kTag, MPI_COMM_WORLD), "MPI_Send");
  }

  std::vector<uint8_t> receive(int from, int* sender) override {
    MPI_Status st;
    check(MPI_Probe(from < 0 ? MPI_ANY_SOURCE : from, kTag, MPI_COMM_WORLD, &st), "MPI_Probe");
    int n = 0;
    MPI_Get_count(&st, MPI_BYTE, &n);
    std::vector<uint8_t> bytes(static_cast<size_t>(n));
    check(MPI_Recv(bytes.data(), n, MPI_BYTE, st.MPI_SOURCE, kTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE), "MPI_Recv");
    if (sender) *sender = st.MPI_SOURCE;
    return bytes;
  }

 private:
  void check(int code, const char* call) const {
    if (code == MPI_SUCCESS) return;
    char text[MPI_MAX_ERROR_STRING];
    int len = 0;
    MPI_Error_string(code, text, &len);
    throw Error(rank_name(*this) + ": " + call + " failed (" + std::string(text, len) +
                "); another rank may have died, see mpirun's report");
  }
  int rank_ = 0, size_ = 1;
};

World* g_world = nullptr;

// Started by a process manager (mpirun, srun): it sets one of these for every rank.
bool launched() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
    if (std::getenv(v)) return true;
  return false;
}

}  // namespace

void start(int* argc, char*** argv) {
  if (!launched()) return;  // run alone: no MPI at all
  int provided = 0;
  // Only the main thread calls MPI; worker threads never do.
  MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
  g_world = new World();
  set_cluster(g_world);
}

void finish() {
  if (!g_world) return;
  set_cluster(nullptr);
  delete g_world;
  g_world = nullptr;
  MPI_Finalize();
}

void abort(int code) {
  if (!g_world) return;
  std::fflush(stdout);
  std::fflush(stderr);
  MPI_Abort(MPI_COMM_WORLD, code);
}

}  // namespace hilorl::mpi
