#include "hilorl/core/components.hpp"

#include <algorithm>
#include <cstddef>
#include <cstring>

#include "hilorl/cpp/plugin.hpp"

namespace hilorl {

std::string resolve_config(const hlr_component& c, const std::string& user_json) {
  // The same validation the C++ helper applies inside plugins, done here once for every plugin
  // (including plugins written in plain C): invalid JSON and unknown keys never reach create().
  try {
    sdk::Config cfg(user_json, c.default_config_json ? c.default_config_json : "{}", c.id);
    return cfg.json_value().dump();
  } catch (const sdk::Error& e) {
    throw Error(e.what());
  } catch (const std::exception& e) {
    throw Error(std::string(c.id) + ": malformed default config in the plugin: " + e.what());
  }
}

template <class Api>
Handle<Api>::Handle(const ComponentRecord& rec, const std::string& config_json, const hlr_host* host)
    : api_(static_cast<const Api*>(rec.component->api)), id_(rec.component->id), library_(rec.library) {
  config_ = resolve_config(*rec.component, config_json);
  char err[2048] = {0};
  hlr_status st = rec.component->create(config_.c_str(), host, &self_, err, sizeof err);
  if (st != HLR_OK || !self_) {
    self_ = nullptr;
    throw Error("cannot create '" + id_ + "' (from " + library_->path() + "): " +
                (err[0] ? err : "create failed with status " + std::to_string(st)));
  }
}

template <class Api>
void Handle<Api>::fail(hlr_status st, const char* what) const {
  const char* msg = api_->last_error ? api_->last_error(self_) : nullptr;
  throw Error(id_ + ": " + what + " failed (status " + std::to_string(st) + ")" +
              (msg && *msg ? std::string(": ") + msg : std::string()));
}

template class Handle<hlr_env_api>;
template class Handle<hlr_predicates_api>;
template class Handle<hlr_policy_api>;
template class Handle<hlr_planner_api>;

Environment::Environment(const ComponentRecord& rec, const std::string& config_json, const hlr_host* host)
    : Handle(rec, config_json, host) {
  spec_.struct_size = sizeof(hlr_env_spec);
  check(api_->get_spec(self_, &spec_), "get_spec");
  if (spec_.observation.dim == 0 || spec_.action.dim == 0)
    throw Error(id_ + ": observation and action spaces must not be empty");
  if (has_initiation()) {
    const bool present = api_->struct_size >= offsetof(hlr_env_api, skill_available) + sizeof(api_->skill_available) &&
                         api_->skill_available != nullptr;
    if (!present) throw Error(id_ + ": declares HLR_ENV_HAS_INITIATION but has no skill_available (built for ABI 1.0?)");
  }
}

void Environment::skill_available(uint32_t* out) {
  if (!has_initiation()) {
    std::fill(out, out + spec_.skill_count, 1u);
    return;
  }
  check(api_->skill_available(self_, out), "skill_available");
  bool any = false;
  for (uint32_t k = 0; k < spec_.skill_count; ++k) {
    if (out[k] > 1) throw Error(id_ + ": skill_available wrote " + std::to_string(out[k]) + " for skill " + std::to_string(k) + " (expected 0 or 1)");
    any = any || out[k];
  }
  if (!any) throw Error(id_ + ": skill_available: no skill may start in this state");
}

std::vector<std::string> Environment::metric_names() const {
  std::vector<std::string> out;
  for (uint32_t i = 0; i < spec_.metric_count; ++i) out.emplace_back(spec_.metric_names[i]);
  return out;
}

std::vector<std::string> Environment::skill_names() const {
  std::vector<std::string> out;
  for (uint32_t i = 0; i < spec_.skill_count; ++i) out.emplace_back(spec_.skills[i].name);
  return out;
}

std::vector<uint8_t> Environment::save_state() const {
  return read_blob("save_state", [&](uint8_t* b, uint64_t cap, uint64_t* size) {
    return api_->save_state(self_, b, cap, size);
  });
}

void Environment::restore_state(const std::vector<uint8_t>& blob) {
  check(api_->restore_state(self_, blob.data(), blob.size()), "restore_state");
}

std::string Environment::render_svg() const {
  std::vector<uint8_t> b = read_blob("render_svg", [&](uint8_t* buf, uint64_t cap, uint64_t* size) {
    return api_->render_svg(self_, reinterpret_cast<char*>(buf), cap, size);
  });
  return std::string(b.begin(), std::find(b.begin(), b.end(), uint8_t(0)));
}

PredicateGenerator::PredicateGenerator(const ComponentRecord& rec, const std::string& config_json,
                                       const hlr_host* host, const hlr_box& observation)
    : Handle(rec, config_json, host) {
  check(api_->bind(self_, &observation), "bind");
  count_ = api_->count(self_);
}

hlr_predicate_info PredicateGenerator::describe(uint32_t i) const {
  hlr_predicate_info info{};
  info.struct_size = sizeof info;
  check(api_->describe(self_, i, &info), "describe");
  return info;
}

Policy::Policy(const ComponentRecord& rec, const std::string& config_json, const hlr_host* host,
               const hlr_box& observation, const hlr_box& action, uint64_t seed)
    : Handle(rec, config_json, host) {
  check(api_->bind(self_, &observation, &action, seed), "bind");
}

hlr_policy_stats Policy::update(uint32_t n) {
  hlr_policy_stats s{};
  s.struct_size = sizeof s;
  check(api_->update(self_, n, &s), "update");
  return s;
}

std::vector<uint8_t> Policy::save(uint32_t flags) const {
  return read_blob("save", [&](uint8_t* b, uint64_t cap, uint64_t* size) {
    return api_->save(self_, flags, b, cap, size);
  });
}

void Policy::load(const std::vector<uint8_t>& blob) { check(api_->load(self_, blob.data(), blob.size()), "load"); }

Planner::Planner(const ComponentRecord& rec, const std::string& config_json, const hlr_host* host,
                 uint32_t inputs, uint32_t options, uint64_t seed)
    : Handle(rec, config_json, host), inputs_(inputs), options_(options) {
  check(api_->bind(self_, inputs, options, seed), "bind");
}

hlr_planner_params Planner::params() {
  hlr_planner_params p{};
  p.struct_size = sizeof p;
  check(api_->params(self_, &p), "params");
  return p;
}

hlr_planner_schedule Planner::schedule(uint32_t event, bool succeeded) {
  hlr_planner_schedule s{};
  s.struct_size = sizeof s;
  check(api_->schedule(self_, event, succeeded ? 1u : 0u, &s), "schedule");
  return s;
}

PlannerExplanation Planner::explain(uint32_t option) const {
  PlannerExplanation e;
  uint32_t count = 0;
  uint64_t fsize = 0;
  hlr_status st = api_->explain(self_, option, nullptr, 0, &count, nullptr, 0, &fsize);
  if (st != HLR_OK && st != HLR_ERR_BUFFER_TOO_SMALL) fail(st, "explain");
  e.indices.resize(count);
  std::vector<char> text(fsize ? fsize : 1);
  check(api_->explain(self_, option, e.indices.data(), count, &count, text.data(), text.size(), &fsize), "explain");
  e.formula = text.data();
  for (uint32_t i : e.indices)
    if (i >= inputs_) throw Error(id_ + ": explain returned input index " + std::to_string(i) + " >= " + std::to_string(inputs_));
  return e;
}

std::vector<uint8_t> Planner::save() const {
  return read_blob("save", [&](uint8_t* b, uint64_t cap, uint64_t* size) { return api_->save(self_, b, cap, size); });
}

void Planner::load(const std::vector<uint8_t>& blob) { check(api_->load(self_, blob.data(), blob.size()), "load"); }

}  // namespace hilorl
