// libhilorl.so: the C embedding API over the core. Exceptions stop here.
#include "hilorl/hilorl.h"

#include <cstdio>
#include <cstring>
#include <memory>
#include <string>

#include "hilorl/core/automaton.hpp"
#include "hilorl/core/components.hpp"
#include "hilorl/core/run_config.hpp"
#include "hilorl/core/trainer.hpp"
#include "hilorl/core/registry.hpp"

struct hilorl_runtime {
  hilorl::Registry registry;
  mutable std::string error;  // set by the const queries too
  std::vector<std::string> plugin_versions;
};

struct hilorl_env {
  std::unique_ptr<hilorl::Environment> env;
  std::string error;
};

struct hilorl_trainer {
  std::unique_ptr<hilorl::Trainer> trainer;
  std::string error, result;
  hilorl_progress_fn progress = nullptr;
  void* user = nullptr;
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

hlr_status hilorl_runtime_load_plugin(hilorl_runtime* rt, const char* path) {
  if (!rt) return HLR_ERR_INVALID_ARGUMENT;
  if (!path) return null_argument(rt->error, "hilorl_runtime_load_plugin", "path");
  return guarded(rt->error, [&] { rt->registry.load_path(path); });
}

hlr_status hilorl_runtime_load_search_path(hilorl_runtime* rt) {
  if (!rt) return HLR_ERR_INVALID_ARGUMENT;
  return guarded(rt->error, [&] { rt->registry.load_search_path(); });
}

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
  const auto& c = cs[index];
  hilorl_component_info info{sizeof(hilorl_component_info), c.component->kind, c.component->id,
                             c.component->description ? c.component->description : "",
                             c.library->path().c_str(), c.library->entry().version ? c.library->entry().version : ""};
  uint32_t n = out->struct_size && out->struct_size < sizeof info ? out->struct_size : sizeof info;
  std::memcpy(out, &info, n);
  out->struct_size = n;
  return HLR_OK;
}

hilorl_env* hilorl_env_create(hilorl_runtime* rt, const char* id, const char* config_json) {
  if (!rt) return nullptr;
  hilorl_env* out = nullptr;
  guarded(rt->error, [&] {
    if (!id) throw hilorl::Error("hilorl_env_create: id is NULL");
    auto h = std::make_unique<hilorl_env>();
    h->env = std::make_unique<hilorl::Environment>(rt->registry.get(id, HLR_KIND_ENV), config_json ? config_json : "",
                                                   rt->registry.host());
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

hilorl_trainer* hilorl_trainer_create(hilorl_runtime* rt, const char* env_id, const char* config_json, const char* out_dir,
                                      uint32_t flags) {
  if (!rt) return nullptr;
  hilorl_trainer* out = nullptr;
  guarded(rt->error, [&] {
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
    h->trainer = std::make_unique<hilorl::Trainer>(rt->registry, o);
    out = h.release();
  });
  return out;
}

hilorl_trainer* hilorl_trainer_open(hilorl_runtime* rt, const char* run_dir) {
  if (!rt) return nullptr;
  hilorl_trainer* out = nullptr;
  guarded(rt->error, [&] {
    if (!run_dir) throw hilorl::Error("hilorl_trainer_open: run_dir is NULL");
    auto h = std::make_unique<hilorl_trainer>();
    h->trainer = hilorl::Trainer::open_run(rt->registry, run_dir, 0);
    out = h.release();
  });
  return out;
}

void hilorl_trainer_destroy(hilorl_trainer* t) { delete t; }
const char* hilorl_trainer_last_error(const hilorl_trainer* t) { return t ? t->error.c_str() : "trainer is NULL"; }
const char* hilorl_trainer_result_json(const hilorl_trainer* t) { return t ? t->result.c_str() : ""; }

hlr_status hilorl_trainer_set_progress(hilorl_trainer* t, hilorl_progress_fn fn, void* user) {
  if (!t) return HLR_ERR_INVALID_ARGUMENT;
  t->progress = fn;
  t->user = user;
  return HLR_OK;
}

hlr_status hilorl_trainer_run(hilorl_trainer* t) {
  if (!t) return HLR_ERR_INVALID_ARGUMENT;
  return guarded(t->error, [&] { t->result = t->trainer->run().to_json().dump(); });
}

hlr_status hilorl_trainer_evaluate(hilorl_trainer* t, uint32_t episodes) {
  if (!t) return HLR_ERR_INVALID_ARGUMENT;
  return guarded(t->error, [&] { t->result = t->trainer->evaluate(episodes).to_json().dump(); });
}

hlr_status hilorl_trainer_synthesise(hilorl_trainer* t, uint32_t traces, uint32_t replay_episodes, const char* out_dir) {
  if (!t) return HLR_ERR_INVALID_ARGUMENT;
  return guarded(t->error, [&] {
    std::string dir = out_dir && *out_dir ? out_dir : t->trainer->out_dir() + "/automaton";
    t->result = hilorl::synthesise_and_write(t->trainer->hierarchy(), t->trainer->config(), traces, replay_episodes, dir)
                    .to_json()
                    .dump();
  });
}

}  // extern "C"
