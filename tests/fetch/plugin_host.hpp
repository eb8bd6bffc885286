// The Fetch tests' instances over the core's host wrapper (tests/common/plugin_component.hpp):
// an environment with its observation buffer and lookups by name whose calls return the
// plugin's status (checked by the caller), and a bound policy.
#pragma once

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "../common/plugin_component.hpp"

namespace fetch_test {

struct Env : hilorl::Environment {
  std::vector<double> obs, metrics_buf;

  explicit Env(const hilorl::ComponentRecord& rec, const std::string& config = "{}")
      : Environment(rec, config, hilorl::default_host()), obs(obs_dim()), metrics_buf(spec().metric_count) {}

  hlr_status reset(uint64_t seed) { return api_->reset(self_, seed, obs.data()); }
  hlr_status skill_reset(uint32_t skill, uint64_t seed) { return capabilities().skill_reset(self_, skill, seed, obs.data()); }
  hlr_status step(const double* action, hlr_step_result* r) {
    r->struct_size = sizeof *r;
    return api_->step(self_, action, obs.data(), r);
  }
  double metric(const std::string& name) {
    metrics(metrics_buf.data());
    for (uint32_t i = 0; i < spec().metric_count; ++i)
      if (name == spec().metric_names[i]) return metrics_buf[i];
    throw std::runtime_error("no metric " + name);
  }
  uint32_t feature(const std::string& name) const {
    for (uint32_t i = 0; i < obs_dim(); ++i)
      if (name == spec().observation.names[i]) return i;
    throw std::runtime_error("no feature " + name);
  }
  std::vector<uint8_t> save() {
    uint64_t size = 0;
    EXPECT_EQ(capabilities().save_state(self_, nullptr, 0, &size), HLR_ERR_BUFFER_TOO_SMALL);
    std::vector<uint8_t> blob(size);
    EXPECT_EQ(capabilities().save_state(self_, blob.data(), blob.size(), &size), HLR_OK) << error();
    return blob;
  }
  std::string error() const { return hilorl_test::last_error(*this); }
};

// A policy bound to an environment's spaces, acting deterministically.
struct Policy : hilorl::Policy {
  Policy(const hilorl::ComponentRecord& rec, const hlr_env_spec& spec, const std::string& config = "{}")
      : hilorl::Policy(rec, config, hilorl::default_host(), spec.observation, spec.action, 1) {}
  void act(const double* obs, double* action) { hilorl::Policy::act(1, obs, false, action); }
};

}  // namespace fetch_test
