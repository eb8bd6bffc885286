// Built twice (dup_a, dup_b): two files providing the same component id.
#include "hilorl/cpp/plugin.hpp"
namespace {
using namespace hilorl::sdk;
struct Dup final : Predicates {
  Dup(const Config&, Host) {}
  void bind(const Box&) override {}
  uint32_t count() const override { return 0; }
  const PredicateInfo& describe(uint32_t) const override { throw Error(HLR_ERR_INVALID_ARGUMENT, "none"); }
  void evaluate(uint32_t, const double*, double*) override {}
};
const hilorl::sdk::Component kComponents[] = {predicates_component<Dup>("predicates.dup", "A duplicate id.", "{}")};
}  // namespace
HLR_SDK_PLUGIN("dup", "0.0.1", kComponents)
