// The Fetch task as an sdk::Env: config parsing and the spec, shared by both engine plugins.
#pragma once

#include <memory>

#include "hilorl/cpp/config.hpp"
#include "hilorl/cpp/interfaces.hpp"
#include "hilorl_fetch/task.hpp"

namespace hilorl::fetch {

// Every config key with its default (the sdk validates user keys against it).
extern const char* const kFetchDefaultsJson;
extern const char* const kFetchDocsJson;  // what each config key means

TaskConfig parse_config(const sdk::Config& cfg);

class FetchEnv : public sdk::Env {
 public:
  FetchEnv(const sdk::Config& cfg, std::unique_ptr<Physics> physics);
  sdk::EnvSpec spec() const override;
  void reset(uint64_t seed, double* obs) override { task_.reset(seed, obs); }
  sdk::StepResult step(const double* action, double* obs) override;
  void metrics(double* out) const override { task_.metrics(out); }
  void skill_reset(uint32_t skill, uint64_t seed, double* obs) override { task_.skill_reset(skill, seed, obs); }
  void skill_status(uint32_t skill, double* reward, uint32_t* done) const override {
    task_.skill_status(skill, reward, done);
  }
  void skill_available(bool* out) const override { task_.skill_available(out); }
  std::vector<uint8_t> save_state() const override { return task_.save(); }
  void restore_state(const uint8_t* data, uint64_t size) override { task_.restore(data, size); }
  std::string render_svg() const override { return task_.render_svg(); }
  FetchTask& task() { return task_; }

 private:
  std::string id_;
  FetchTask task_;
};

// One engine's plugin class: FetchEnvOn<&make_bullet_physics>.
template <std::unique_ptr<Physics> (*Make)()>
class FetchEnvOn : public FetchEnv {
 public:
  FetchEnvOn(const sdk::Config& cfg, sdk::Host) : FetchEnv(cfg, Make()) {}
};

}  // namespace hilorl::fetch
