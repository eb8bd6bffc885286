// libhilorl.so: the C embedding API over the core. Exceptions stop here.
#include "hilorl/hilorl.h"

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <random>
#include <string>

#include "hilorl/core/automaton.hpp"
#include "hilorl/core/components.hpp"
#include "hilorl/core/run_config.hpp"
#include "hilorl/core/trainer.hpp"
#include "kit.hpp"
#include "hilorl/core/registry.hpp"
#include "hilorl/core/report.hpp"
#include "hilorl/cpp/rng.hpp"
#include "hilorl/cpp/serial.hpp"

struct hilorl_runtime {
  hilorl::Registry registry;
  std::string result;
  mutable std::string error;  // set by the const queries too
  mutable hlr_status status = HLR_OK;
  std::vector<std::string> plugin_versions;
};

struct hilorl_env {
  std::unique_ptr<hilorl::Environment> env;
  std::string error;
  std::string config;
  uint64_t episode_seed = 0;
  // The stream of unseeded resets (Gymnasium's np_random): reseeded by every seeded reset.
  uint64_t stream = 0;
  bool stream_seeded = false;
};

struct hilorl_predicates {
  std::unique_ptr<hilorl::PredicateGenerator> gen;
  std::string error;
  std::vector<std::string> ids, texts;
  uint32_t obs_dim = 0;
};

struct hilorl_trainer {
  std::unique_ptr<hilorl::Trainer> trainer;
  std::string error, result, config;
  hlr_status status = HLR_OK;
  hilorl_progress_fn progress = nullptr;
  void* user = nullptr;
  std::atomic<bool> interrupt{false};
};

namespace {

// Run fn; on an exception store its message in `error` and return the status it carries.
template <class F>
hlr_status guarded(std::string& error, F&& fn) {
  try {
    fn();
    error.clear();
    return HLR_OK;
  } catch (const hilorl::Error& e) {
    error = e.what();
    return e.status;
  } catch (const std::bad_alloc&) {
    error = "out of memory";
  } catch (const std::exception& e) {
    error = e.what();
  } catch (...) {
    error = "unknown error";
  }
  return HLR_ERR_INTERNAL;
}

// The same for a handle that also keeps the status of its last call.
template <class H, class F>
hlr_status guarded_h(H& h, F&& fn) {
  h.status = guarded(h.error, std::forward<F>(fn));
  return h.status;
}

// A NULL argument: the message names the function and the argument.
hlr_status null_argument(std::string& error, const char* function, const char* argument) {
  error = std::string(function) + ": " + argument + " is NULL";
  return HLR_ERR_INVALID_ARGUMENT;
}

std::string hex(uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%x", v);
  return buf;
}

const hlr_box* space_of(const hilorl_env* env, uint32_t space) {
  if (!env) return nullptr;
  if (space == HILORL_SPACE_OBSERVATION) return &env->env->spec().observation;
  if (space == HILORL_SPACE_ACTION) return &env->env->spec().action;
  return nullptr;
}

// A buffer of the wrong length is the caller's error, named before anything is read or written.
void check_len(const char* function, const char* what, uint64_t got, uint64_t want) {
  if (got != want)
    throw hilorl::Error(std::string(function) + ": " + what + " has " + std::to_string(got) + " elements, expected " +
                        std::to_string(want));
}

void fill_info(const hilorl::ComponentRecord& c, hilorl_component_info* out) {
  const hlr_plugin& e = c.library->entry();
  const char* docs = nullptr;
  for (uint32_t i = 0; i < e.component_count; ++i)
    if (&e.components[i] == c.component) docs = hilorl::config_docs(e, i);
  hilorl_component_info info{sizeof(hilorl_component_info), c.component->kind, c.component->id,
                             c.component->description ? c.component->description : "",
                             c.library->path().c_str(), e.version ? e.version : "",
                             c.component->default_config_json ? c.component->default_config_json : "{}",
                             docs ? docs : "{}"};
  uint32_t n = out->struct_size && out->struct_size < sizeof info ? out->struct_size : sizeof info;
  std::memcpy(out, &info, n);
  out->struct_size = n;
}

// The env handle's own part of a saved state, before the plugin's blob.
constexpr uint32_t kEnvStateMagic = 0x45524C48;  // "HLRE"

}  // namespace

extern "C" {

const char* hilorl_version(void) { return HILORL_VERSION; }
hlr_version hilorl_abi_version(void) { return HLR_ABI_VERSION_INIT; }

hilorl_runtime* hilorl_runtime_create(void) {
  try {
    return new hilorl_runtime();
  } catch (...) {
    return nullptr;
  }
}

void hilorl_runtime_destroy(hilorl_runtime* rt) { delete rt; }

const char* hilorl_runtime_last_error(const hilorl_runtime* rt) { return rt ? rt->error.c_str() : "runtime is NULL"; }
hlr_status hilorl_runtime_last_status(const hilorl_runtime* rt) { return rt ? rt->status : HLR_ERR_INVALID_ARGUMENT; }

hlr_status hilorl_runtime_register_plugin(hilorl_runtime* rt, const hlr_plugin* entry, const char* name) {
  if (!rt) return HLR_ERR_INVALID_ARGUMENT;
  if (!entry) return rt->status = null_argument(rt->error, "hilorl_runtime_register_plugin", "entry");
  if (!name || !*name) return rt->status = null_argument(rt->error, "hilorl_runtime_register_plugin", "name");
  return guarded_h(*rt, [&] { rt->registry.add_in_process(*entry, name); });
}

hlr_status hilorl_runtime_load_plugin(hilorl_runtime* rt, const char* path) {
  if (!rt) return HLR_ERR_INVALID_ARGUMENT;
  if (!path) return null_argument(rt->error, "hilorl_runtime_load_plugin", "path");
  return guarded_h(*rt, [&] { rt->registry.load_path(path); });
}

hlr_status hilorl_runtime_load_search_path(hilorl_runtime* rt) {
  if (!rt) return HLR_ERR_INVALID_ARGUMENT;
  return guarded_h(*rt, [&] { rt->registry.load_search_path(); });
}

hlr_status hilorl_runtime_check_component(hilorl_runtime* rt, const char* id, const char* options_json) {
  if (!rt) return HLR_ERR_INVALID_ARGUMENT;
  if (!id) return rt->status = null_argument(rt->error, "hilorl_runtime_check_component", "id");
  return guarded_h(*rt, [&] {
    const hilorl::ComponentRecord* rec = rt->registry.find(id);
    if (!rec) throw hilorl::Error("hilorl_runtime_check_component: no component with id '" + std::string(id) + "' is loaded");
    nlohmann::json o = nlohmann::json::object();
    if (options_json && *options_json) {
      try {
        o = nlohmann::json::parse(options_json);
      } catch (const nlohmann::json::exception& e) {
        throw hilorl::Error(std::string("hilorl_runtime_check_component: options_json is not JSON: ") + e.what());
      }
    }
    if (!o.is_object()) throw hilorl::Error("hilorl_runtime_check_component: options_json is not a JSON object");
    hilorl::conformance::Options opt;
    opt.component = id;
    for (auto it = o.begin(); it != o.end(); ++it) {
      const std::string& k = it.key();
      try {
        if (k == "seed") opt.seed = it->get<uint64_t>();
        else if (k == "config") opt.config = it->dump();
        else if (k == "env") opt.env = it->get<std::string>();
        else if (k == "env_config") opt.env_config = it->dump();
        else throw hilorl::Error("hilorl_runtime_check_component: unknown option '" + k + "' (known: seed, config, env, env_config)");
      } catch (const nlohmann::json::exception&) {
        throw hilorl::Error("hilorl_runtime_check_component: option '" + k + "' has the wrong type");
      }
    }
    rt->result = hilorl::conformance::run_checks_in_process(*rec, opt).dump();
  });
}

const char* hilorl_runtime_result_json(const hilorl_runtime* rt) { return rt ? rt->result.c_str() : ""; }

uint32_t hilorl_runtime_skipped_count(const hilorl_runtime* rt) {
  return rt ? static_cast<uint32_t>(rt->registry.skipped().size()) : 0;
}

hlr_status hilorl_runtime_skipped(const hilorl_runtime* rt, uint32_t index, const char** path, const char** reason) {
  if (!rt) return HLR_ERR_INVALID_ARGUMENT;
  if (!path) return null_argument(rt->error, "hilorl_runtime_skipped", "path");
  if (!reason) return null_argument(rt->error, "hilorl_runtime_skipped", "reason");
  const auto& s = rt->registry.skipped();
  if (index >= s.size()) {
    rt->error = "hilorl_runtime_skipped: index " + std::to_string(index) + " is out of range (" + std::to_string(s.size()) +
                " skipped)";
    return HLR_ERR_INVALID_ARGUMENT;
  }
  *path = s[index].path.c_str();
  *reason = s[index].reason.c_str();
  return HLR_OK;
}

void hilorl_set_output_checks(uint32_t on) { hilorl::set_output_checks(on != 0); }

uint32_t hilorl_runtime_component_count(const hilorl_runtime* rt) {
  return rt ? static_cast<uint32_t>(rt->registry.components().size()) : 0;
}

hlr_status hilorl_runtime_component(const hilorl_runtime* rt, uint32_t index, hilorl_component_info* out) {
  if (!rt) return HLR_ERR_INVALID_ARGUMENT;
  if (!out) return null_argument(rt->error, "hilorl_runtime_component", "out");
  const auto& cs = rt->registry.components();
  if (index >= cs.size()) {
    rt->error = "hilorl_runtime_component: index " + std::to_string(index) + " is out of range (" +
                std::to_string(cs.size()) + " components loaded)";
    return HLR_ERR_INVALID_ARGUMENT;
  }
  fill_info(cs[index], out);
  return HLR_OK;
}

hlr_status hilorl_runtime_find_component(const hilorl_runtime* rt, const char* id, hilorl_component_info* out) {
  if (!rt) return HLR_ERR_INVALID_ARGUMENT;
  if (!id) return rt->status = null_argument(rt->error, "hilorl_runtime_find_component", "id");
  if (!out) return rt->status = null_argument(rt->error, "hilorl_runtime_find_component", "out");
  return guarded_h(*rt, [&] {
    const hilorl::ComponentRecord* c = rt->registry.find(id);
    if (!c) {
      std::string known;
      for (const auto& r : rt->registry.components()) known += (known.empty() ? "" : ", ") + std::string(r.component->id);
      throw hilorl::Error("no component with id '" + std::string(id) + "' is loaded (loaded: " +
                          (known.empty() ? "none" : known) + ")");
    }
    fill_info(*c, out);
  });
}

hilorl_env* hilorl_env_create(hilorl_runtime* rt, const char* id, const char* config_json) {
  if (!rt) return nullptr;
  hilorl_env* out = nullptr;
  guarded_h(*rt, [&] {
    if (!id) throw hilorl::Error("hilorl_env_create: id is NULL");
    auto h = std::make_unique<hilorl_env>();
    h->env = std::make_unique<hilorl::Environment>(rt->registry.get(id, HLR_KIND_ENV), config_json ? config_json : "",
                                                   rt->registry.host());
    h->config = h->env->config();
    out = h.release();
  });
  return out;
}

void hilorl_env_destroy(hilorl_env* env) { delete env; }
const char* hilorl_env_last_error(const hilorl_env* env) { return env ? env->error.c_str() : "env is NULL"; }
const hlr_env_spec* hilorl_env_spec(const hilorl_env* env) { return env ? &env->env->spec() : nullptr; }
uint32_t hilorl_env_observation_dim(const hilorl_env* env) { return env ? env->env->obs_dim() : 0; }
uint32_t hilorl_env_action_dim(const hilorl_env* env) { return env ? env->env->act_dim() : 0; }

hlr_status hilorl_env_reset(hilorl_env* env, uint64_t seed, double* obs) {
  if (!env) return HLR_ERR_INVALID_ARGUMENT;
  if (!obs) return null_argument(env->error, "hilorl_env_reset", "obs");
  return guarded(env->error, [&] { env->env->reset(seed, obs); });
}

hlr_status hilorl_env_step(hilorl_env* env, const double* action, double* obs, double* reward, uint32_t* terminated,
                           uint32_t* truncated) {
  if (!env) return HLR_ERR_INVALID_ARGUMENT;
  if (!action) return null_argument(env->error, "hilorl_env_step", "action");
  if (!obs) return null_argument(env->error, "hilorl_env_step", "obs");
  return guarded(env->error, [&] {
    hlr_step_result r = env->env->step(action, obs);
    if (reward) *reward = r.reward;
    if (terminated) *terminated = r.terminated;
    if (truncated) *truncated = r.truncated;
  });
}

hlr_status hilorl_env_metrics(hilorl_env* env, double* out) {
  if (!env) return HLR_ERR_INVALID_ARGUMENT;
  if (!out) return null_argument(env->error, "hilorl_env_metrics", "out");
  return guarded(env->error, [&] { env->env->metrics(out); });
}

const char* hilorl_env_config(const hilorl_env* env) { return env ? env->config.c_str() : ""; }

uint32_t hilorl_env_space_dim(const hilorl_env* env, uint32_t space) {
  const hlr_box* b = space_of(env, space);
  return b ? b->dim : 0;
}

hlr_status hilorl_env_space_bounds(hilorl_env* env, uint32_t space, double* low, double* high, uint32_t len) {
  if (!env) return HLR_ERR_INVALID_ARGUMENT;
  return guarded(env->error, [&] {
    const hlr_box* b = space_of(env, space);
    if (!b) throw hilorl::Error("hilorl_env_space_bounds: unknown space " + std::to_string(space));
    check_len("hilorl_env_space_bounds", space ? "the action bounds" : "the observation bounds", len, b->dim);
    if (low) std::memcpy(low, b->low, sizeof(double) * b->dim);
    if (high) std::memcpy(high, b->high, sizeof(double) * b->dim);
  });
}

const char* hilorl_env_space_name(const hilorl_env* env, uint32_t space, uint32_t index) {
  const hlr_box* b = space_of(env, space);
  return b && index < b->dim ? b->names[index] : nullptr;
}

const char* hilorl_env_space_doc(const hilorl_env* env, uint32_t space, uint32_t index) {
  const hlr_box* b = space_of(env, space);
  if (!b || index >= b->dim) return nullptr;
  const auto& docs = space ? env->env->capabilities().action_docs : env->env->capabilities().observation_docs;
  return index < docs.size() ? docs[index].c_str() : "";
}

uint32_t hilorl_env_capabilities(const hilorl_env* env) {
  if (!env) return 0;
  const hilorl::Environment& e = *env->env;
  return (e.can_render() ? HILORL_ENV_CAN_RENDER : 0u) | (e.can_save() ? HILORL_ENV_CAN_SAVE : 0u) |
         (e.skill_count() ? HILORL_ENV_HAS_SKILLS : 0u) | (e.has_initiation() ? HILORL_ENV_HAS_INITIATION : 0u);
}

uint32_t hilorl_env_max_episode_steps(const hilorl_env* env) { return env ? env->env->spec().max_episode_steps : 0; }
uint32_t hilorl_env_metric_count(const hilorl_env* env) { return env ? env->env->spec().metric_count : 0; }
const char* hilorl_env_metric_name(const hilorl_env* env, uint32_t index) {
  return env && index < env->env->spec().metric_count ? env->env->spec().metric_names[index] : nullptr;
}
uint32_t hilorl_env_success_metric(const hilorl_env* env) { return env ? env->env->spec().success_metric : UINT32_MAX; }

hlr_status hilorl_env_reset_ex(hilorl_env* env, uint32_t flags, uint64_t seed, double* obs, uint32_t obs_len) {
  if (!env) return HLR_ERR_INVALID_ARGUMENT;
  if (!obs) return null_argument(env->error, "hilorl_env_reset_ex", "obs");
  return guarded(env->error, [&] {
    if (flags & ~HILORL_RESET_UNSEEDED) throw hilorl::Error("hilorl_env_reset_ex: unknown flag bits 0x" + hex(flags & ~HILORL_RESET_UNSEEDED));
    check_len("hilorl_env_reset_ex", "obs", obs_len, env->env->obs_dim());
    uint64_t s = seed;
    if (flags & HILORL_RESET_UNSEEDED) {
      if (!env->stream_seeded) {
        std::random_device rd;
        env->stream = (uint64_t(rd()) << 32) ^ rd();
        env->stream_seeded = true;
      }
      hilorl::sdk::Rng r(env->stream);
      s = r.next();
      env->stream = r.next();
    } else {
      // The first episode of a seeded stream is the seed itself: reset(seed=s) is the same
      // episode as `hilorl rollout --seed s` and hilorl_env_reset(env, s).
      hilorl::sdk::Rng r(seed ^ 0x9E3779B97F4A7C15ull);
      env->stream = r.next();
      env->stream_seeded = true;
    }
    env->env->reset(s, obs);
    env->episode_seed = s;
  });
}

uint64_t hilorl_env_episode_seed(const hilorl_env* env) { return env ? env->episode_seed : 0; }

hlr_status hilorl_env_step_ex(hilorl_env* env, const double* action, uint32_t action_len, double* obs, uint32_t obs_len,
                              double* reward, uint32_t* terminated, uint32_t* truncated) {
  if (!env) return HLR_ERR_INVALID_ARGUMENT;
  if (!action) return null_argument(env->error, "hilorl_env_step_ex", "action");
  if (!obs) return null_argument(env->error, "hilorl_env_step_ex", "obs");
  return guarded(env->error, [&] {
    check_len("hilorl_env_step_ex", "action", action_len, env->env->act_dim());
    check_len("hilorl_env_step_ex", "obs", obs_len, env->env->obs_dim());
    const hlr_box& a = env->env->spec().action;
    for (uint32_t i = 0; i < action_len; ++i)
      if (!std::isfinite(action[i]))
        throw hilorl::Error(env->env->id() + ": step: action[" + std::to_string(i) + " (" + a.names[i] + ")] is " +
                                (std::isnan(action[i]) ? "NaN" : "infinite") + ", not a finite number",
                            HLR_ERR_NUMERIC);
    hlr_step_result r = env->env->step(action, obs);
    if (reward) *reward = r.reward;
    if (terminated) *terminated = r.terminated;
    if (truncated) *truncated = r.truncated;
  });
}

hlr_status hilorl_env_metrics_ex(hilorl_env* env, double* out, uint32_t len) {
  if (!env) return HLR_ERR_INVALID_ARGUMENT;
  if (!out && len) return null_argument(env->error, "hilorl_env_metrics_ex", "out");
  return guarded(env->error, [&] {
    check_len("hilorl_env_metrics_ex", "out", len, env->env->spec().metric_count);
    if (len) env->env->metrics(out);
  });
}

uint32_t hilorl_env_skill_count(const hilorl_env* env) { return env ? env->env->skill_count() : 0; }

hlr_status hilorl_env_skill(hilorl_env* env, uint32_t index, const char** name, const char** description) {
  if (!env) return HLR_ERR_INVALID_ARGUMENT;
  return guarded(env->error, [&] {
    const auto& caps = env->env->capabilities();
    if (index >= caps.skill_names.size())
      throw hilorl::Error("hilorl_env_skill: index " + std::to_string(index) + " is out of range (" +
                          std::to_string(caps.skill_names.size()) + " skills)");
    if (name) *name = caps.skill_names[index].c_str();
    if (description) *description = caps.skill_descriptions[index].c_str();
  });
}

hlr_status hilorl_env_render_svg(hilorl_env* env, char* buffer, uint64_t capacity, uint64_t* size) {
  if (!env) return HLR_ERR_INVALID_ARGUMENT;
  if (!size) return null_argument(env->error, "hilorl_env_render_svg", "size");
  hlr_status st = HLR_OK;
  hlr_status g = guarded(env->error, [&] {
    if (!env->env->can_render())
      throw hilorl::Error(env->env->id() + ": render: the environment cannot render (no " HLR_EXT_ENV_RENDER_SVG ")",
                          HLR_ERR_UNSUPPORTED);
    const std::string svg = env->env->render_svg();
    *size = svg.size() + 1;
    if (!buffer || capacity < *size) {
      st = HLR_ERR_BUFFER_TOO_SMALL;
      return;
    }
    std::memcpy(buffer, svg.c_str(), svg.size() + 1);
  });
  return g != HLR_OK ? g : st;
}

hlr_status hilorl_env_save(hilorl_env* env, uint8_t* buffer, uint64_t capacity, uint64_t* size) {
  if (!env) return HLR_ERR_INVALID_ARGUMENT;
  if (!size) return null_argument(env->error, "hilorl_env_save", "size");
  hlr_status st = HLR_OK;
  hlr_status g = guarded(env->error, [&] {
    if (!env->env->can_save())
      throw hilorl::Error(env->env->id() + ": save: the environment cannot save its state (no " HLR_EXT_ENV_STATE ")",
                          HLR_ERR_UNSUPPORTED);
    hilorl::sdk::Writer w;
    w.put<uint32_t>(kEnvStateMagic);
    w.put<uint32_t>(1);  // format version
    w.put<uint64_t>(env->episode_seed);
    w.put<uint64_t>(env->stream);
    w.put<uint32_t>(env->stream_seeded ? 1 : 0);
    w.put_vector(env->env->save_state());
    w.seal();
    const auto& blob = w.bytes;
    *size = blob.size();
    if (!buffer || capacity < *size) {
      st = HLR_ERR_BUFFER_TOO_SMALL;
      return;
    }
    std::memcpy(buffer, blob.data(), blob.size());
  });
  return g != HLR_OK ? g : st;
}

hlr_status hilorl_env_restore(hilorl_env* env, const uint8_t* buffer, uint64_t size) {
  if (!env) return HLR_ERR_INVALID_ARGUMENT;
  if (!buffer && size) return null_argument(env->error, "hilorl_env_restore", "buffer");
  return guarded(env->error, [&] {
    if (!env->env->can_save())
      throw hilorl::Error(env->env->id() + ": restore: the environment cannot restore a state (no " HLR_EXT_ENV_STATE ")",
                          HLR_ERR_UNSUPPORTED);
    std::vector<uint8_t> blob;
    uint64_t seed = 0, stream = 0;
    uint32_t seeded = 0;
    try {
      auto r = hilorl::sdk::Reader::sealed(buffer, size, env->env->id() + ": restore");
      r.expect_magic(kEnvStateMagic, 1);
      seed = r.get<uint64_t>();
      stream = r.get<uint64_t>();
      seeded = r.get<uint32_t>();
      blob = r.get_vector<uint8_t>();
      r.expect_end();
    } catch (const hilorl::sdk::Error& e) {
      throw hilorl::Error(e.what(), HLR_ERR_CORRUPT);
    }
    env->env->restore_state(blob);
    env->episode_seed = seed;
    env->stream = stream;
    env->stream_seeded = seeded != 0;
  });
}

uint32_t hilorl_env_predicate_hint_count(const hilorl_env* env) {
  return env ? static_cast<uint32_t>(env->env->predicate_hints().size()) : 0;
}

hlr_status hilorl_env_predicate_hint(hilorl_env* env, uint32_t index, const char** component, const char** config_json) {
  if (!env) return HLR_ERR_INVALID_ARGUMENT;
  return guarded(env->error, [&] {
    const auto& h = env->env->predicate_hints();
    if (index >= h.size())
      throw hilorl::Error("hilorl_env_predicate_hint: index " + std::to_string(index) + " is out of range (" +
                          std::to_string(h.size()) + " hints)");
    if (component) *component = h[index].component.c_str();
    if (config_json) *config_json = h[index].config_json.c_str();
  });
}

hilorl_predicates* hilorl_predicates_create(hilorl_runtime* rt, const char* id, const char* config_json, const hilorl_env* env) {
  if (!rt) return nullptr;
  hilorl_predicates* out = nullptr;
  guarded_h(*rt, [&] {
    if (!id) throw hilorl::Error("hilorl_predicates_create: id is NULL");
    if (!env) throw hilorl::Error("hilorl_predicates_create: env is NULL");
    std::string cfg = config_json ? config_json : "";
    if (cfg == "env-default") {
      const std::string* hint = env->env->predicate_hint(id);
      if (!hint) throw hilorl::Error("hilorl_predicates_create: " + env->env->id() + " has no default config for '" + id + "'");
      cfg = *hint;
    }
    auto h = std::make_unique<hilorl_predicates>();
    h->gen = std::make_unique<hilorl::PredicateGenerator>(rt->registry.get(id, HLR_KIND_PREDICATES), cfg,
                                                           rt->registry.host(), env->env->spec().observation);
    for (uint32_t i = 0; i < h->gen->count(); ++i) {
      const hlr_predicate_info info = h->gen->describe(i);
      h->ids.emplace_back(info.id ? info.id : "");
      h->texts.emplace_back(info.text ? info.text : "");
    }
    h->obs_dim = env->env->obs_dim();
    out = h.release();
  });
  return out;
}

void hilorl_predicates_destroy(hilorl_predicates* p) { delete p; }
const char* hilorl_predicates_last_error(const hilorl_predicates* p) { return p ? p->error.c_str() : "predicates is NULL"; }
uint32_t hilorl_predicates_count(const hilorl_predicates* p) { return p ? p->gen->count() : 0; }

hlr_status hilorl_predicates_describe(hilorl_predicates* p, uint32_t index, const char** id, const char** text) {
  if (!p) return HLR_ERR_INVALID_ARGUMENT;
  return guarded(p->error, [&] {
    if (index >= p->ids.size())
      throw hilorl::Error("hilorl_predicates_describe: index " + std::to_string(index) + " is out of range (" +
                          std::to_string(p->ids.size()) + " predicates)");
    if (id) *id = p->ids[index].c_str();
    if (text) *text = p->texts[index].c_str();
  });
}

hlr_status hilorl_predicates_evaluate(hilorl_predicates* p, uint32_t batch, const double* obs, uint64_t obs_len, double* out,
                                      uint64_t out_len) {
  if (!p) return HLR_ERR_INVALID_ARGUMENT;
  if (!obs) return null_argument(p->error, "hilorl_predicates_evaluate", "obs");
  if (!out) return null_argument(p->error, "hilorl_predicates_evaluate", "out");
  return guarded(p->error, [&] {
    check_len("hilorl_predicates_evaluate", "obs", obs_len, uint64_t(batch) * p->obs_dim);
    check_len("hilorl_predicates_evaluate", "out", out_len, uint64_t(batch) * p->gen->count());
    if (batch) p->gen->evaluate(batch, obs, out);
  });
}

hilorl_trainer* hilorl_trainer_create(hilorl_runtime* rt, const char* env_id, const char* config_json, const char* out_dir,
                                      uint32_t flags) {
  if (!rt) return nullptr;
  hilorl_trainer* out = nullptr;
  guarded_h(*rt, [&] {
    if (!out_dir || !*out_dir) throw hilorl::Error("hilorl_trainer_create: out_dir is NULL or empty");
    constexpr uint32_t known = HILORL_TRAIN_NO_JOINT | HILORL_TRAIN_FLAT | HILORL_TRAIN_RESUME;
    if (flags & ~known)
      throw hilorl::Error("hilorl_trainer_create: unknown flag bits 0x" + hex(flags & ~known) +
                          " (known: HILORL_TRAIN_NO_JOINT, HILORL_TRAIN_FLAT, HILORL_TRAIN_RESUME)");
    auto h = std::make_unique<hilorl_trainer>();
    hilorl::TrainOptions o;
    o.config = hilorl::resolve_run_config(env_id ? env_id : "", config_json ? config_json : "", {});
    o.out_dir = out_dir;
    o.no_joint = flags & HILORL_TRAIN_NO_JOINT;
    o.flat = flags & HILORL_TRAIN_FLAT;
    o.resume = flags & HILORL_TRAIN_RESUME;
    hilorl_trainer* raw = h.get();
    o.progress = [raw](const hilorl::Progress& p) {
      if (!raw->progress) return;
      auto it = p.metrics.find(p.stage.rfind("pretrain", 0) == 0 ? "skill_success" : "success");
      raw->progress(raw->user, p.stage.c_str(), p.epoch, p.epochs, p.env_steps, it == p.metrics.end() ? 0.0 : it->second);
    };
    o.interrupt = &raw->interrupt;
    h->config = o.config.dump();
    h->trainer = std::make_unique<hilorl::Trainer>(rt->registry, o);
    out = h.release();
  });
  return out;
}

hilorl_trainer* hilorl_trainer_open(hilorl_runtime* rt, const char* run_dir) {
  if (!rt) return nullptr;
  hilorl_trainer* out = nullptr;
  guarded_h(*rt, [&] {
    if (!run_dir) throw hilorl::Error("hilorl_trainer_open: run_dir is NULL");
    auto h = std::make_unique<hilorl_trainer>();
    h->trainer = hilorl::Trainer::open_run(rt->registry, run_dir, 0);
    h->config = h->trainer->config().dump();
    out = h.release();
  });
  return out;
}

void hilorl_trainer_destroy(hilorl_trainer* t) { delete t; }
const char* hilorl_trainer_last_error(const hilorl_trainer* t) { return t ? t->error.c_str() : "trainer is NULL"; }
const char* hilorl_trainer_result_json(const hilorl_trainer* t) { return t ? t->result.c_str() : ""; }
hlr_status hilorl_trainer_last_status(const hilorl_trainer* t) { return t ? t->status : HLR_ERR_INVALID_ARGUMENT; }
const char* hilorl_trainer_config_json(const hilorl_trainer* t) { return t ? t->config.c_str() : ""; }
const char* hilorl_trainer_out_dir(const hilorl_trainer* t) { return t ? t->trainer->out_dir().c_str() : ""; }
void hilorl_trainer_interrupt(hilorl_trainer* t) {
  if (t) t->interrupt = true;
}

hlr_status hilorl_trainer_report(hilorl_trainer* t, uint32_t frames) {
  if (!t) return HLR_ERR_INVALID_ARGUMENT;
  return guarded_h(*t, [&] {
    t->result = nlohmann::json{{"report", hilorl::write_run_report(t->trainer.get(), t->trainer->out_dir(), frames)}}.dump();
  });
}

hlr_status hilorl_trainer_set_progress(hilorl_trainer* t, hilorl_progress_fn fn, void* user) {
  if (!t) return HLR_ERR_INVALID_ARGUMENT;
  t->progress = fn;
  t->user = user;
  return HLR_OK;
}

hlr_status hilorl_trainer_run(hilorl_trainer* t) {
  if (!t) return HLR_ERR_INVALID_ARGUMENT;
  t->interrupt = false;
  return guarded_h(*t, [&] {
    try {
      t->result = t->trainer->run().to_json().dump();
    } catch (const hilorl::Interrupted& e) {
      throw hilorl::Error(e.what(), HLR_ERR_STATE);
    }
  });
}

hlr_status hilorl_trainer_evaluate(hilorl_trainer* t, uint32_t episodes) {
  if (!t) return HLR_ERR_INVALID_ARGUMENT;
  return guarded_h(*t, [&] { t->result = t->trainer->evaluate(episodes).to_json().dump(); });
}

hlr_status hilorl_trainer_synthesise(hilorl_trainer* t, uint32_t traces, uint32_t replay_episodes, const char* out_dir) {
  if (!t) return HLR_ERR_INVALID_ARGUMENT;
  return guarded_h(*t, [&] {
    std::string dir = out_dir && *out_dir ? out_dir : t->trainer->out_dir() + "/automaton";
    t->result = hilorl::synthesise_and_write(t->trainer->hierarchy(), t->trainer->config(), traces, replay_episodes, dir)
                    .to_json()
                    .dump();
  });
}

}  // extern "C"
