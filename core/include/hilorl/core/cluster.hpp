// The processes a job runs on, as the core sees them: ranks 0 .. size() - 1 that exchange bytes.
// Without MPI (or outside mpirun) there is one rank; hilorl's command line, built with MPI and
// started by mpirun or srun, installs the ranks of MPI_COMM_WORLD (mpi_cluster.cpp). Nothing
// else in the core knows about MPI.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace hilorl {

class Cluster {
 public:
  virtual ~Cluster() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  // Collective: every rank's bytes, in rank order, on every rank.
  virtual std::vector<std::vector<uint8_t>> allgather(const std::vector<uint8_t>& mine) = 0;
  // Point to point (a work queue): the bytes go to rank `to`; receive() waits for the next
  // message from rank `from` (-1: from any rank) and says who sent it.
  virtual void send(int to, const std::vector<uint8_t>& bytes) = 0;
  virtual std::vector<uint8_t> receive(int from, int* sender) = 0;
};

// The process's ranks: a single rank unless the command line installed others.
Cluster& cluster();
void set_cluster(Cluster* c);

// "rank R of N" for messages.
std::string rank_name(const Cluster& c);

}  // namespace hilorl
