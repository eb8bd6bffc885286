#include "hilorl/core/cluster.hpp"

#include "hilorl/core/error.hpp"

namespace hilorl {

namespace {

class SingleRank : public Cluster {
 public:
  int rank() const override { return 0; }
  int size() const override { return 1; }
  std::vector<std::vector<uint8_t>> allgather(const std::vector<uint8_t>& mine) override { return {mine}; }
  void send(int to, const std::vector<uint8_t>&) override {
    throw Error("no rank " + std::to_string(to) + " to send to: this process runs alone");
  }
  std::vector<uint8_t> receive(int, int*) override { throw Error("no other rank to receive from: this process runs alone"); }
};

SingleRank g_single;
Cluster* g_cluster = &g_single;

}  // namespace

Cluster& cluster() { return *g_cluster; }
void set_cluster(Cluster* c) { g_cluster = c ? c : &g_single; }

std::string rank_name(const Cluster& c) { return "rank " + std::to_string(c.rank()) + " of " + std::to_string(c.size()); }

}  // namespace hilorl
