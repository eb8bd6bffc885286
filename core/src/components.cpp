#include "hilorl/core/components.hpp"

#include <algorithm>
#include <cstddef>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <initializer_list>
#include <utility>

#include "hilorl/cpp/config.hpp"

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
  hlr_status st;
  {
    PluginCall in(id_.c_str(), "create");
    st = rec.component->create(config_.c_str(), host, &self_, err, sizeof err);
  }
  if (st != HLR_OK || !self_) {
    self_ = nullptr;
    throw Error("cannot create '" + id_ + "' (from " + library_->path() + "): " +
                    (err[0] ? err : "create failed with status " + std::to_string(st)),
                st == HLR_OK ? HLR_ERR_INTERNAL : st);
  }
}

template <class Api>
void Handle<Api>::fail(hlr_status st, const char* what) const {
  const char* msg = api_->last_error ? api_->last_error(self_) : nullptr;
  throw Error(id_ + ": " + what + " failed (status " + std::to_string(st) + ")" +
                  (msg && *msg ? std::string(": ") + msg : std::string()),
              st);
}

template <class Api>
void Handle<Api>::bad_output(const char* what, const std::string& detail, hlr_status st) const {
  const CallRecord& r = this_thread_calls();
  std::string where = r.in_episode ? " (episode seed " + std::to_string(r.episode.load()) + ", step " + std::to_string(r.step.load()) + ")" : "";
  throw Error(id_ + ": " + what + " returned " + detail + where +
                  " (the runtime checks plugin outputs; --no-output-checks turns the checks off)",
              st);
}

namespace {

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace

template class Handle<hlr_env_api>;
template class Handle<hlr_predicates_api>;
template class Handle<hlr_policy_api>;
template class Handle<hlr_planner_api>;

Environment::Environment(const ComponentRecord& rec, const std::string& config_json, const hlr_host* host)
    : Handle(rec, config_json, host) {
  spec_.struct_size = sizeof(hlr_env_spec);
  call("get_spec", [&] { return api_->get_spec(self_, &spec_); });
  if (spec_.observation.dim == 0 || spec_.action.dim == 0)
    throw Error(id_ + ": observation and action spaces must not be empty");
  const bool extensions =
      api_->struct_size >= offsetof(hlr_env_api, get_extension) + sizeof(api_->get_extension) && api_->get_extension;
  if (extensions)
    read_extensions();
  else
    read_abi_1_1();
  // Nothing above the wrapper reads the 1.1 way: one source of truth, whichever ABI built the plugin.
  spec_.flags = 0;
  spec_.skill_count = 0;
  spec_.skills = nullptr;
  spec_.default_predicates_json = nullptr;
}

namespace {

// Fields appended to an extension in a later version are read only when struct_size covers them;
// version 1 must be whole.
template <class Ext>
void check_size(const Ext* ext, const std::string& who, const char* id) {
  if (ext->struct_size < sizeof(Ext))
    throw Error(who + ": extension '" + id + "' has struct_size " + std::to_string(ext->struct_size) + ", less than the " +
                std::to_string(sizeof(Ext)) + " bytes of its version 1");
}

// Every function of an offered extension is required: it is offered whole or not at all.
void require_complete(const std::string& who, const char* id, std::initializer_list<std::pair<const char*, bool>> fns) {
  for (const auto& [name, present] : fns)
    if (!present) throw Error(who + ": extension '" + id + "' is incomplete: its " + name + " is NULL");
}

}  // namespace

void Environment::read_extensions() {
  caps_.extensions = true;
  auto get = [&](const char* id) {
    PluginCall in(id_.c_str(), "get_extension");
    return api_->get_extension(self_, id);
  };
  if (const auto* e = static_cast<const hlr_env_skills*>(get(HLR_EXT_ENV_SKILLS))) {
    check_size(e, id_, HLR_EXT_ENV_SKILLS);
    require_complete(id_, HLR_EXT_ENV_SKILLS, {{"count", e->count != nullptr}, {"info", e->info != nullptr},
                                               {"reset", e->reset != nullptr}, {"status", e->status != nullptr}});
    uint32_t n;
    {
      PluginCall in(id_.c_str(), "skills.count");
      n = e->count(self_);
    }
    if (n == 0) throw Error(id_ + ": extension '" HLR_EXT_ENV_SKILLS "' offers 0 skills (offer none instead)");
    for (uint32_t k = 0; k < n; ++k) {
      hlr_skill_info info{};
      info.struct_size = sizeof info;
      call("skills.info", [&] { return e->info(self_, k, &info); });
      add_skill(k, info);
    }
    caps_.skill_reset = e->reset;
    caps_.skill_status = e->status;
  }
  if (const auto* e = static_cast<const hlr_env_initiation*>(get(HLR_EXT_ENV_INITIATION))) {
    check_size(e, id_, HLR_EXT_ENV_INITIATION);
    require_complete(id_, HLR_EXT_ENV_INITIATION, {{"available", e->available != nullptr}});
    if (caps_.skill_names.empty())
      throw Error(id_ + ": extension '" HLR_EXT_ENV_INITIATION "' without '" HLR_EXT_ENV_SKILLS "' (initiation sets of no skills)");
    caps_.skill_available = e->available;
  }
  if (const auto* e = static_cast<const hlr_env_state*>(get(HLR_EXT_ENV_STATE))) {
    check_size(e, id_, HLR_EXT_ENV_STATE);
    require_complete(id_, HLR_EXT_ENV_STATE, {{"save", e->save != nullptr}, {"restore", e->restore != nullptr}});
    caps_.save_state = e->save;
    caps_.restore_state = e->restore;
  }
  if (const auto* e = static_cast<const hlr_env_render_svg*>(get(HLR_EXT_ENV_RENDER_SVG))) {
    check_size(e, id_, HLR_EXT_ENV_RENDER_SVG);
    require_complete(id_, HLR_EXT_ENV_RENDER_SVG, {{"render", e->render != nullptr}});
    caps_.render_svg = e->render;
  }
  if (const auto* e = static_cast<const hlr_env_predicate_hints*>(get(HLR_EXT_ENV_PREDICATE_HINTS))) {
    check_size(e, id_, HLR_EXT_ENV_PREDICATE_HINTS);
    require_complete(id_, HLR_EXT_ENV_PREDICATE_HINTS, {{"count", e->count != nullptr}, {"get", e->get != nullptr}});
    uint32_t n;
    {
      PluginCall in(id_.c_str(), "predicate_hints.count");
      n = e->count(self_);
    }
    for (uint32_t i = 0; i < n; ++i) {
      hlr_predicate_hint h{};
      h.struct_size = sizeof h;
      call("predicate_hints.get", [&] { return e->get(self_, i, &h); });
      if (!h.component || !*h.component || !h.config_json)
        throw Error(id_ + ": predicate hint " + std::to_string(i) + " has no component id or a NULL config");
      caps_.predicate_hints.push_back({h.component, h.config_json});
    }
  }
  if (const auto* e = static_cast<const hlr_env_space_docs*>(get(HLR_EXT_ENV_SPACE_DOCS))) {
    check_size(e, id_, HLR_EXT_ENV_SPACE_DOCS);
    require_complete(id_, HLR_EXT_ENV_SPACE_DOCS, {{"observation", e->observation != nullptr}, {"action", e->action != nullptr}});
    const auto read = [](const char* const* docs, uint32_t n, std::vector<std::string>& out) {
      for (uint32_t i = 0; i < n; ++i) out.emplace_back(docs[i] ? docs[i] : "");
    };
    read(e->observation, spec_.observation.dim, caps_.observation_docs);
    read(e->action, spec_.action.dim, caps_.action_docs);
  }
}

void Environment::read_abi_1_1() {
  // A flag promises its functions (env.h): refuse the flag without them here, so no caller ever
  // follows a NULL pointer.
  const uint32_t flags = spec_.flags;
  if (spec_.skill_count) {
    if (!spec_.skills) throw Error(id_ + ": skill_count is " + std::to_string(spec_.skill_count) + " but skills is NULL");
    if (!api_->skill_reset || !api_->skill_status)
      throw Error(id_ + ": declares " + std::to_string(spec_.skill_count) + " skills but skill_reset or skill_status is NULL");
    for (uint32_t k = 0; k < spec_.skill_count; ++k) add_skill(k, spec_.skills[k]);
    caps_.skill_reset = api_->skill_reset;
    caps_.skill_status = api_->skill_status;
  }
  if (flags & HLR_ENV_CAN_SAVE) {
    if (!api_->save_state || !api_->restore_state)
      throw Error(id_ + ": declares HLR_ENV_CAN_SAVE but save_state or restore_state is NULL");
    caps_.save_state = api_->save_state;
    caps_.restore_state = api_->restore_state;
  }
  if (flags & HLR_ENV_CAN_RENDER) {
    if (!api_->render_svg) throw Error(id_ + ": declares HLR_ENV_CAN_RENDER but render_svg is NULL");
    caps_.render_svg = api_->render_svg;
  }
  if (flags & HLR_ENV_HAS_INITIATION) {
    const bool present = api_->struct_size >= offsetof(hlr_env_api, skill_available) + sizeof(api_->skill_available) &&
                         api_->skill_available != nullptr;
    if (!present) throw Error(id_ + ": declares HLR_ENV_HAS_INITIATION but has no skill_available (built for ABI 1.0?)");
    if (caps_.skill_names.empty()) throw Error(id_ + ": declares HLR_ENV_HAS_INITIATION without skills");
    caps_.skill_available = api_->skill_available;
  }
  // In 1.1 the default predicates were predicates.interval's config by definition.
  if (spec_.default_predicates_json) caps_.predicate_hints.push_back({"predicates.interval", spec_.default_predicates_json});
}

void Environment::add_skill(uint32_t k, const hlr_skill_info& info) {
  if (!info.name || !*info.name) throw Error(id_ + ": skill " + std::to_string(k) + " has no name");
  caps_.skill_names.emplace_back(info.name);
  caps_.skill_descriptions.emplace_back(info.description ? info.description : "");
}

const std::string* Environment::predicate_hint(const std::string& component) const {
  for (const PredicateHint& h : caps_.predicate_hints)
    if (h.component == component) return &h.config_json;
  return nullptr;
}

void Environment::check_observation(const char* what, const double* obs) const {
  if (!output_checks()) return;
  const hlr_box& b = spec_.observation;
  for (uint32_t i = 0; i < b.dim; ++i) {
    const double v = obs[i];
    if (std::isfinite(v) && v >= b.low[i] && v <= b.high[i]) continue;
    const std::string name = "observation[" + std::to_string(i) + " (" + b.names[i] + ")] = " + number(v);
    if (!std::isfinite(v)) bad_output(what, name + ", not a finite number");
    bad_output(what, name + ", outside its bounds [" + number(b.low[i]) + ", " + number(b.high[i]) + "]", HLR_ERR_INTERNAL);
  }
}

void Environment::reset(uint64_t seed, double* obs) {
  CallRecord& r = this_thread_calls();
  r.episode.store(seed, std::memory_order_relaxed);
  r.step.store(0, std::memory_order_relaxed);
  r.in_episode.store(true, std::memory_order_relaxed);
  call("reset", [&] { return api_->reset(self_, seed, obs); });
  check_observation("reset", obs);
}

void Environment::skill_reset(uint32_t skill, uint64_t seed, double* obs) {
  CallRecord& r = this_thread_calls();
  r.episode.store(seed, std::memory_order_relaxed);
  r.step.store(0, std::memory_order_relaxed);
  r.in_episode.store(true, std::memory_order_relaxed);
  if (!caps_.skill_reset) throw Error(id_ + ": skill_reset: the environment has no skills");
  call("skill_reset", [&] { return caps_.skill_reset(self_, skill, seed, obs); });
  check_observation("skill_reset", obs);
}

hlr_step_result Environment::step(const double* action, double* obs) {
  CallRecord& rec = this_thread_calls();
  rec.step.fetch_add(1, std::memory_order_relaxed);
  hlr_step_result r{sizeof(hlr_step_result), 0, 0, 0.0};
  call("step", [&] { return api_->step(self_, action, obs, &r); });
  check_observation("step", obs);
  if (output_checks() && !std::isfinite(r.reward)) bad_output("step", "reward " + number(r.reward) + ", not a finite number");
  return r;
}

void Environment::skill_status(uint32_t skill, double* reward, uint32_t* done) {
  if (!caps_.skill_status) throw Error(id_ + ": skill_status: the environment has no skills");
  call("skill_status", [&] { return caps_.skill_status(self_, skill, reward, done); });
  if (output_checks() && !std::isfinite(*reward))
    bad_output("skill_status", "skill " + std::to_string(skill) + " reward " + number(*reward) + ", not a finite number");
}

void Environment::skill_available(uint32_t* out) {
  const uint32_t n = skill_count();
  if (!has_initiation()) {
    std::fill(out, out + n, 1u);
    return;
  }
  call("skill_available", [&] { return caps_.skill_available(self_, out); });
  bool any = false;
  for (uint32_t k = 0; k < n; ++k) {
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

std::vector<uint8_t> Environment::save_state() const {
  if (!can_save()) throw Error(id_ + ": save_state: the environment cannot save its state (no " HLR_EXT_ENV_STATE ")");
  return read_blob("save_state", [&](uint8_t* b, uint64_t cap, uint64_t* size) { return caps_.save_state(self_, b, cap, size); });
}

void Environment::restore_state(const std::vector<uint8_t>& blob) {
  if (!can_save()) throw Error(id_ + ": restore_state: the environment cannot save its state (no " HLR_EXT_ENV_STATE ")");
  call("restore_state", [&] { return caps_.restore_state(self_, blob.data(), blob.size()); });
}

std::string Environment::render_svg() const {
  if (!can_render()) throw Error(id_ + ": render_svg: the environment cannot render (no " HLR_EXT_ENV_RENDER_SVG ")");
  std::vector<uint8_t> b = read_blob("render_svg", [&](uint8_t* buf, uint64_t cap, uint64_t* size) {
    return caps_.render_svg(self_, reinterpret_cast<char*>(buf), cap, size);
  });
  return std::string(b.begin(), std::find(b.begin(), b.end(), uint8_t(0)));
}

PredicateGenerator::PredicateGenerator(const ComponentRecord& rec, const std::string& config_json,
                                       const hlr_host* host, const hlr_box& observation)
    : Handle(rec, config_json, host), obs_dim_(observation.dim) {
  call("bind", [&] { return api_->bind(self_, &observation); });
  {
    PluginCall in(id_.c_str(), "count");
    count_ = api_->count(self_);
  }
  // Each predicate's description and sources, once: an index beyond the observation is a bug in
  // the generator that would otherwise surface as a wrong explanation.
  for (uint32_t i = 0; i < count_ && output_checks(); ++i) {
    const hlr_predicate_info info = describe(i);
    if (!info.id || !*info.id) bad_output("describe", "predicate " + std::to_string(i) + " without an id", HLR_ERR_INTERNAL);
    if (info.source_count && !info.sources)
      bad_output("describe", "predicate " + std::to_string(i) + " with " + std::to_string(info.source_count) + " sources and a NULL list",
                 HLR_ERR_INTERNAL);
    for (uint32_t k = 0; k < info.source_count; ++k)
      if (info.sources[k] >= obs_dim_)
        bad_output("describe", "predicate " + std::to_string(i) + " (" + info.id + ") reading observation feature " +
                                   std::to_string(info.sources[k]) + ", beyond the observation's " + std::to_string(obs_dim_),
                   HLR_ERR_INTERNAL);
  }
}

void PredicateGenerator::evaluate(uint32_t batch, const double* obs, double* out) {
  call("evaluate", [&] { return api_->evaluate(self_, batch, obs, out); });
  if (!output_checks()) return;
  const size_t n = static_cast<size_t>(batch) * count_;
  for (size_t j = 0; j < n; ++j) {
    if (out[j] >= 0.0 && out[j] <= 1.0) continue;  // false for NaN too
    const uint32_t i = static_cast<uint32_t>(j % count_);
    const hlr_predicate_info info = describe(i);
    bad_output("evaluate", "predicate " + std::to_string(i) + " (" + info.id + ") = " + number(out[j]) +
                               (batch > 1 ? " for batch row " + std::to_string(j / count_) : std::string()) +
                               ", outside [0, 1]",
               std::isfinite(out[j]) ? HLR_ERR_INTERNAL : HLR_ERR_NUMERIC);
  }
}

hlr_predicate_info PredicateGenerator::describe(uint32_t i) const {
  hlr_predicate_info info{};
  info.struct_size = sizeof info;
  call("describe", [&] { return api_->describe(self_, i, &info); });
  return info;
}

Policy::Policy(const ComponentRecord& rec, const std::string& config_json, const hlr_host* host,
               const hlr_box& observation, const hlr_box& action, uint64_t seed)
    : Handle(rec, config_json, host), act_dim_(action.dim) {
  call("bind", [&] { return api_->bind(self_, &observation, &action, seed); });
}

void Policy::act(uint32_t batch, const double* obs, bool explore, double* action) {
  call("act", [&] { return api_->act(self_, batch, obs, explore ? 1u : 0u, action); });
  if (!output_checks()) return;
  const size_t n = static_cast<size_t>(batch) * act_dim_;
  for (size_t j = 0; j < n; ++j)
    if (!std::isfinite(action[j])) bad_output("act", "action[" + std::to_string(j % act_dim_) + "] = " + number(action[j]) + ", not a finite number");
}

hlr_policy_stats Policy::update(uint32_t n) {
  hlr_policy_stats s{};
  s.struct_size = sizeof s;
  call("update", [&] { return api_->update(self_, n, &s); });
  return s;
}

std::vector<uint8_t> Policy::save(uint32_t flags) const {
  return read_blob("save", [&](uint8_t* b, uint64_t cap, uint64_t* size) {
    return api_->save(self_, flags, b, cap, size);
  });
}

void Policy::load(const std::vector<uint8_t>& blob) { call("load", [&] { return api_->load(self_, blob.data(), blob.size()); }); }

Planner::Planner(const ComponentRecord& rec, const std::string& config_json, const hlr_host* host,
                 uint32_t inputs, uint32_t options, uint64_t seed)
    : Handle(rec, config_json, host), inputs_(inputs), options_(options) {
  call("bind", [&] { return api_->bind(self_, inputs, options, seed); });
}

void Planner::forward(uint32_t batch, const double* preds, bool train, uint64_t noise_seed, double* logits) {
  call("forward", [&] { return api_->forward(self_, batch, preds, train ? 1u : 0u, noise_seed, logits); });
  if (!output_checks()) return;
  const size_t n = static_cast<size_t>(batch) * options_;
  for (size_t j = 0; j < n; ++j)
    if (!std::isfinite(logits[j]))
      bad_output("forward", "logit " + std::to_string(j % options_) + " = " + number(logits[j]) + ", not a finite number");
}

hlr_planner_params Planner::params() {
  hlr_planner_params p{};
  p.struct_size = sizeof p;
  call("params", [&] { return api_->params(self_, &p); });
  return p;
}

hlr_planner_schedule Planner::schedule(uint32_t event, bool succeeded) {
  hlr_planner_schedule s{};
  s.struct_size = sizeof s;
  call("schedule", [&] { return api_->schedule(self_, event, succeeded ? 1u : 0u, &s); });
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
  call("explain", [&] { return api_->explain(self_, option, e.indices.data(), count, &count, text.data(), text.size(), &fsize); });
  e.formula = text.data();
  for (uint32_t i : e.indices)
    if (i >= inputs_) throw Error(id_ + ": explain returned input index " + std::to_string(i) + " >= " + std::to_string(inputs_));
  return e;
}

std::vector<uint8_t> Planner::save() const {
  return read_blob("save", [&](uint8_t* b, uint64_t cap, uint64_t* size) { return api_->save(self_, b, cap, size); });
}

void Planner::load(const std::vector<uint8_t>& blob) { call("load", [&] { return api_->load(self_, blob.data(), blob.size()); }); }

}  // namespace hilorl
