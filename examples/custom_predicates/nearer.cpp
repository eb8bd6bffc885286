// An expert predicate for env.waypoints: "A is nearer than B" (d_a < d_b), with a margin.
// It binds to the observation by feature name, so it works for any environment that names
// two distance features (configurable).
#include "hilorl/cpp/plugin.hpp"

namespace {

using namespace hilorl::sdk;

class Nearer final : public Predicates {
 public:
  Nearer(const Config& cfg, Host)
      : first_(cfg.get<std::string>("first")), second_(cfg.get<std::string>("second")),
        margin_(cfg.get<double>("margin")) {}

  void bind(const Box& obs) override {
    i_ = index_of(obs, first_);
    j_ = index_of(obs, second_);
    info_.id = "nearer(" + first_ + "," + second_ + ")";
    info_.text = first_ + " < " + second_ + " - " + std::to_string(margin_);
    info_.sources = {i_, j_};
    dim_ = obs.dim();
  }
  uint32_t count() const override { return 1; }
  const PredicateInfo& describe(uint32_t) const override { return info_; }
  void evaluate(uint32_t batch, const double* obs, double* out) override {
    for (uint32_t b = 0; b < batch; ++b) out[b] = obs[b * dim_ + i_] < obs[b * dim_ + j_] - margin_ ? 1.0 : 0.0;
  }

 private:
  static uint32_t index_of(const Box& obs, const std::string& name) {
    for (uint32_t i = 0; i < obs.dim(); ++i)
      if (obs.names[i] == name) return i;
    throw Error(HLR_ERR_INVALID_ARGUMENT, "predicates.nearer: the observation has no feature '" + name + "'");
  }
  std::string first_, second_;
  double margin_;
  uint32_t i_ = 0, j_ = 0, dim_ = 0;
  PredicateInfo info_;
};

const hilorl::sdk::Component kComponents[] = {hilorl::sdk::predicates_component<Nearer>(
    "predicates.nearer", "True when one distance feature is smaller than another (an expert predicate).",
    R"({"first": "d_a", "second": "d_b", "margin": 0.0})",
    R"({"first": "the feature that must be smaller", "second": "the feature it is compared with", "margin": "how much smaller first must be"})")};

}  // namespace

HLR_SDK_PLUGIN("nearer-predicates", "1.0.0", kComponents)
