// hilorl ABI helper: the boundary. Adapters turn a class implementing one of the interfaces into
// its component's C table, catching every exception (it becomes a status plus the instance's
// last-error message), and component descriptors plus HLR_SDK_PLUGIN define the plugin entry.
// The env adapter offers an environment's optional capabilities as extensions (hilorl/ext/env.h)
// and leaves the ABI 1.1 slots and spec fields empty. It also enforces the env contract once for
// every environment: reset before step, no step after the episode ended, NaN / Inf actions
// rejected, actions clipped to the bounds, truncation at max_episode_steps, and observations and
// rewards checked finite. Header-only.
#ifndef HILORL_CPP_ADAPTERS_HPP
#define HILORL_CPP_ADAPTERS_HPP

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "hilorl/cpp/config.hpp"
#include "hilorl/cpp/error.hpp"
#include "hilorl/cpp/interfaces.hpp"
#include "hilorl/plugin.h"

namespace hilorl::sdk {

namespace detail {

template <class T>
struct Instance {
  std::unique_ptr<T> impl;
  std::string error;
  std::vector<uint8_t> blob;  // cache for the two-call idiom
  std::string text;
};

template <class T>
Instance<T>* self_of(void* s) {
  return static_cast<Instance<T>*>(s);
}

// Run `fn` and turn any exception into a status and the instance's message.
template <class T, class F>
hlr_status guard(void* s, const char* what, F&& fn) noexcept {
  auto* inst = self_of<T>(s);
  if (!inst) return HLR_ERR_INVALID_ARGUMENT;
  try {
    fn(*inst);
    inst->error.clear();
    return HLR_OK;
  } catch (const Error& e) {
    inst->error = std::string(what) + ": " + e.what();
    return e.status;
  } catch (const std::exception& e) {
    inst->error = std::string(what) + ": " + e.what();
    return HLR_ERR_INTERNAL;
  } catch (...) {
    inst->error = std::string(what) + ": unknown exception";
    return HLR_ERR_INTERNAL;
  }
}

inline void write_error(char* buf, uint32_t cap, const std::string& msg) {
  if (!buf || cap == 0) return;
  size_t n = std::min<size_t>(msg.size(), cap - 1);
  std::memcpy(buf, msg.data(), n);
  buf[n] = '\0';
}

// Copy a struct to a caller whose struct_size may be older (smaller) or newer than ours: no more
// than either size is written, and struct_size says how much was.
template <class S>
void copy_sized(const S& from, S* out) {
  const uint32_t n = std::min<uint32_t>(out->struct_size ? out->struct_size : sizeof(S), sizeof(S));
  std::memcpy(static_cast<void*>(out), &from, n);
  out->struct_size = n;
}

// Copy `data` out with the two-call idiom.
inline hlr_status copy_out(const void* data, uint64_t n, void* buffer, uint64_t capacity,
                           uint64_t* size) {
  if (size) *size = n;
  if (!buffer || capacity < n) return HLR_ERR_BUFFER_TOO_SMALL;
  if (n) std::memcpy(buffer, data, n);
  return HLR_OK;
}

template <class T, class Wrap>
hlr_status create(const char* id, const char* defaults, const char* config, const hlr_host* host,
                  void** self, char* error, uint32_t error_capacity) noexcept {
  if (self) *self = nullptr;
  try {
    if (!self) throw Error(HLR_ERR_INVALID_ARGUMENT, "create: self is NULL");
    Config cfg(config, defaults, id);
    auto inst = std::make_unique<Wrap>();
    inst->impl = std::make_unique<T>(cfg, Host(host));
    inst->init();
    *self = inst.release();
    return HLR_OK;
  } catch (const Error& e) {
    write_error(error, error_capacity, e.what());
    return e.status;
  } catch (const std::exception& e) {
    write_error(error, error_capacity, std::string(id) + ": " + e.what());
    return HLR_ERR_INTERNAL;
  } catch (...) {
    write_error(error, error_capacity, std::string(id) + ": unknown exception in create");
    return HLR_ERR_INTERNAL;
  }
}

inline const char* last_error_of(const std::string& e) { return e.c_str(); }

}  // namespace detail

template <class T>
struct EnvAdapter : detail::Instance<T> {
  EnvSpec spec;
  std::vector<const char*> obs_names, act_names, metric_ptrs;
  std::vector<hlr_skill_info> skill_infos;
  std::vector<hlr_predicate_hint> hints;
  std::vector<const char*> obs_docs, act_docs;
  hlr_env_space_docs space_docs{};  // offered when either space is documented
  hlr_env_spec c_spec{};
  std::vector<double> clipped;
  std::unique_ptr<bool[]> available;  // skill_available's scratch (std::vector<bool> has no bool*)
  uint32_t success_index = UINT32_MAX;
  bool running = false;

  void init() {
    spec = this->impl->spec();
    c_spec.struct_size = sizeof(hlr_env_spec);
    c_spec.observation = spec.observation.view(obs_names);
    c_spec.action = spec.action.view(act_names);
    c_spec.max_episode_steps = spec.max_episode_steps;
    for (const auto& m : spec.metric_names) metric_ptrs.push_back(m.c_str());
    c_spec.metric_count = static_cast<uint32_t>(metric_ptrs.size());
    c_spec.metric_names = metric_ptrs.data();
    for (const auto& s : spec.skills)
      skill_infos.push_back(hlr_skill_info{sizeof(hlr_skill_info), s.name.c_str(), s.description.c_str()});
    for (const auto& h : spec.predicate_hints)
      hints.push_back(hlr_predicate_hint{sizeof(hlr_predicate_hint), h.component.c_str(), h.config_json.c_str()});
    const auto docs_of = [](const Box& b, std::vector<const char*>& out) {
      require(b.docs.empty() || b.docs.size() == b.names.size(), HLR_ERR_INTERNAL,
              "a space's docs must be empty or one per element (" + std::to_string(b.names.size()) + ")");
      for (const auto& d : b.docs) out.push_back(d.c_str());
    };
    docs_of(spec.observation, obs_docs);
    docs_of(spec.action, act_docs);
    if (!obs_docs.empty() || !act_docs.empty()) {
      obs_docs.resize(spec.observation.dim(), nullptr), act_docs.resize(spec.action.dim(), nullptr);
      space_docs = {sizeof(hlr_env_space_docs), obs_docs.data(), act_docs.data()};
    }
    for (size_t i = 0; i < spec.metric_names.size(); ++i)
      if (spec.metric_names[i] == spec.success_metric) success_index = static_cast<uint32_t>(i);
    c_spec.success_metric = success_index;
    clipped.resize(spec.action.dim());
    available.reset(new bool[spec.skills.size()]());
  }

  void check_obs(const double* obs, const char* where) const {
    for (uint32_t i = 0; i < spec.observation.dim(); ++i)
      if (!std::isfinite(obs[i]))
        throw Error(HLR_ERR_NUMERIC, std::string(where) + ": observation[" + std::to_string(i) + "] (" +
                                         spec.observation.names[i] + ") is not finite at step " +
                                         std::to_string(this->impl->elapsed_));
  }

  static hlr_status get_spec(void* s, hlr_env_spec* out) {
    return detail::guard<T>(s, "get_spec", [&](auto&) {
      require(out != nullptr, HLR_ERR_INVALID_ARGUMENT, "out is NULL");
      detail::copy_sized(static_cast<EnvAdapter*>(s)->c_spec, out);
    });
  }
  static hlr_status reset(void* s, uint64_t seed, double* obs) {
    return detail::guard<T>(s, "reset", [&](auto& inst) {
      auto* a = static_cast<EnvAdapter*>(s);
      require(obs != nullptr, HLR_ERR_INVALID_ARGUMENT, "obs is NULL");
      inst.impl->elapsed_ = 0;
      a->running = false;
      inst.impl->reset(seed, obs);
      a->check_obs(obs, "reset");
      a->running = true;
    });
  }
  static hlr_status skill_reset(void* s, uint32_t skill, uint64_t seed, double* obs) {
    return detail::guard<T>(s, "skill_reset", [&](auto& inst) {
      auto* a = static_cast<EnvAdapter*>(s);
      require(obs != nullptr, HLR_ERR_INVALID_ARGUMENT, "obs is NULL");
      require(skill < a->spec.skills.size(), HLR_ERR_INVALID_ARGUMENT,
              "skill " + std::to_string(skill) + " out of range (" + std::to_string(a->spec.skills.size()) + " skills)");
      inst.impl->elapsed_ = 0;
      a->running = false;
      inst.impl->skill_reset(skill, seed, obs);
      a->check_obs(obs, "skill_reset");
      a->running = true;
    });
  }
  static hlr_status step(void* s, const double* action, double* obs, hlr_step_result* out) {
    return detail::guard<T>(s, "step", [&](auto& inst) {
      auto* a = static_cast<EnvAdapter*>(s);
      require(action && obs && out, HLR_ERR_INVALID_ARGUMENT, "NULL argument");
      require(a->running, HLR_ERR_STATE, "step called before reset or after the episode ended");
      const Box& box = a->spec.action;
      for (uint32_t i = 0; i < box.dim(); ++i) {
        if (!std::isfinite(action[i]))
          throw Error(HLR_ERR_NUMERIC, "action[" + std::to_string(i) + "] (" + box.names[i] + ") is not finite");
        a->clipped[i] = std::clamp(action[i], box.low[i], box.high[i]);
      }
      StepResult r = inst.impl->step(a->clipped.data(), obs);
      inst.impl->elapsed_++;
      a->check_obs(obs, "step");
      if (!std::isfinite(r.reward))
        throw Error(HLR_ERR_NUMERIC, "reward is not finite at step " + std::to_string(inst.impl->elapsed_));
      if (a->spec.max_episode_steps && inst.impl->elapsed_ >= a->spec.max_episode_steps && !r.terminated)
        r.truncated = true;
      out->reward = r.reward;
      out->terminated = r.terminated ? 1u : 0u;
      out->truncated = r.truncated ? 1u : 0u;
      if (r.terminated || r.truncated) a->running = false;
    });
  }
  static hlr_status metrics(void* s, double* out) {
    return detail::guard<T>(s, "metrics", [&](auto& inst) {
      require(out != nullptr, HLR_ERR_INVALID_ARGUMENT, "out is NULL");
      inst.impl->metrics(out);
    });
  }
  static hlr_status skill_status(void* s, uint32_t skill, double* reward, uint32_t* done) {
    return detail::guard<T>(s, "skill_status", [&](auto& inst) {
      auto* a = static_cast<EnvAdapter*>(s);
      require(reward && done, HLR_ERR_INVALID_ARGUMENT, "NULL argument");
      if (skill >= a->spec.skills.size())
        throw Error(HLR_ERR_INVALID_ARGUMENT, "skill " + std::to_string(skill) + " out of range");
      inst.impl->skill_status(skill, reward, done);
    });
  }
  static hlr_status save_state(void* s, uint8_t* buf, uint64_t cap, uint64_t* size) {
    hlr_status st = HLR_OK;
    hlr_status g = detail::guard<T>(s, "save_state", [&](auto& inst) {
      auto* a = static_cast<EnvAdapter*>(s);
      // The blob carries the adapter's episode bookkeeping too.
      std::vector<uint8_t> blob = inst.impl->save_state();
      uint8_t tail[5];
      std::memcpy(tail, &inst.impl->elapsed_, 4);
      tail[4] = a->running ? 1 : 0;
      blob.insert(blob.end(), tail, tail + 5);
      st = detail::copy_out(blob.data(), blob.size(), buf, cap, size);
    });
    return g != HLR_OK ? g : st;
  }
  static hlr_status restore_state(void* s, const uint8_t* buf, uint64_t size) {
    return detail::guard<T>(s, "restore_state", [&](auto& inst) {
      auto* a = static_cast<EnvAdapter*>(s);
      require(buf != nullptr && size >= 5, HLR_ERR_CORRUPT, "state blob is empty or truncated");
      inst.impl->restore_state(buf, size - 5);
      std::memcpy(&inst.impl->elapsed_, buf + size - 5, 4);
      a->running = buf[size - 1] != 0;
    });
  }
  static hlr_status render_svg(void* s, char* buf, uint64_t cap, uint64_t* size) {
    hlr_status st = HLR_OK;
    hlr_status g = detail::guard<T>(s, "render_svg", [&](auto& inst) {
      inst.text = inst.impl->render_svg();
      // Include the terminating NUL.
      st = detail::copy_out(inst.text.c_str(), inst.text.size() + 1, buf, cap, size);
    });
    return g != HLR_OK ? g : st;
  }

  static hlr_status skill_available(void* s, uint32_t* out) {
    return detail::guard<T>(s, "skill_available", [&](auto& inst) {
      auto* a = static_cast<EnvAdapter*>(s);
      require(out != nullptr, HLR_ERR_INVALID_ARGUMENT, "available is NULL");
      const size_t n = a->spec.skills.size();
      std::fill(a->available.get(), a->available.get() + n, false);
      inst.impl->skill_available(a->available.get());
      for (size_t k = 0; k < n; ++k) out[k] = a->available[k] ? 1u : 0u;
    });
  }

  // An entry of skill_infos or hints, copied to the caller's struct_size.
  template <class S>
  static hlr_status entry(void* s, const char* what, const std::vector<S>& list, uint32_t i, S* out) {
    return detail::guard<T>(s, what, [&](auto&) {
      require(out != nullptr, HLR_ERR_INVALID_ARGUMENT, "out is NULL");
      require(i < list.size(), HLR_ERR_INVALID_ARGUMENT,
              "index " + std::to_string(i) + " out of range (" + std::to_string(list.size()) + " entries)");
      detail::copy_sized(list[i], out);
    });
  }
  static uint32_t skill_count(void* s) { return static_cast<uint32_t>(static_cast<EnvAdapter*>(s)->skill_infos.size()); }
  static hlr_status skill_info(void* s, uint32_t i, hlr_skill_info* out) {
    return entry(s, "skill_info", static_cast<EnvAdapter*>(s)->skill_infos, i, out);
  }
  static uint32_t hint_count(void* s) { return static_cast<uint32_t>(static_cast<EnvAdapter*>(s)->hints.size()); }
  static hlr_status hint(void* s, uint32_t i, hlr_predicate_hint* out) {
    return entry(s, "predicate_hint", static_cast<EnvAdapter*>(s)->hints, i, out);
  }

  static constexpr hlr_env_skills skills_ext = {sizeof(hlr_env_skills), &skill_count, &skill_info, &skill_reset,
                                                &skill_status};
  static constexpr hlr_env_initiation initiation_ext = {sizeof(hlr_env_initiation), &skill_available};
  static constexpr hlr_env_state state_ext = {sizeof(hlr_env_state), &save_state, &restore_state};
  static constexpr hlr_env_render_svg render_ext = {sizeof(hlr_env_render_svg), &render_svg};
  static constexpr hlr_env_predicate_hints hints_ext = {sizeof(hlr_env_predicate_hints), &hint_count, &hint};

  // The extensions this instance's spec declares; NULL for the others and for unknown ids.
  static const void* get_extension(void* s, const char* id) noexcept {
    const auto* a = static_cast<const EnvAdapter*>(s);
    if (!a || !id) return nullptr;
    const EnvSpec& sp = a->spec;
    const bool skills = !sp.skills.empty();
    const std::pair<const char*, const void*> offered[] = {
        {HLR_EXT_ENV_SKILLS, skills ? &skills_ext : nullptr},
        {HLR_EXT_ENV_INITIATION, skills && sp.initiation ? &initiation_ext : nullptr},
        {HLR_EXT_ENV_STATE, sp.can_save ? &state_ext : nullptr},
        {HLR_EXT_ENV_RENDER_SVG, sp.can_render ? &render_ext : nullptr},
        {HLR_EXT_ENV_PREDICATE_HINTS, sp.predicate_hints.empty() ? nullptr : &hints_ext},
        {HLR_EXT_ENV_SPACE_DOCS, a->space_docs.struct_size ? &a->space_docs : nullptr}};
    for (const auto& [name, ext] : offered)
      if (std::strcmp(id, name) == 0) return ext;
    return nullptr;
  }

  // The ABI 1.1 slots stay NULL: the capabilities are extensions.
  static constexpr hlr_env_api api = {
      sizeof(hlr_env_api),
      [](void* s) { delete static_cast<EnvAdapter*>(s); },
      [](void* s) { return detail::last_error_of(static_cast<EnvAdapter*>(s)->error); },
      &get_spec, &reset, &step, &metrics, nullptr, nullptr,
      nullptr, nullptr, nullptr, nullptr, &get_extension};
};

template <class T>
struct PredicatesAdapter : detail::Instance<T> {
  std::vector<hlr_predicate_info> infos;
  void init() {}
  static constexpr hlr_predicates_api api = {
      sizeof(hlr_predicates_api),
      [](void* s) { delete static_cast<PredicatesAdapter*>(s); },
      [](void* s) { return detail::last_error_of(static_cast<PredicatesAdapter*>(s)->error); },
      [](void* s, const hlr_box* box) {
        return detail::guard<T>(s, "bind", [&](auto& inst) {
          require(box != nullptr, HLR_ERR_INVALID_ARGUMENT, "observation box is NULL");
          inst.impl->bind(Box(*box));
        });
      },
      [](void* s) -> uint32_t {
        try {
          return static_cast<PredicatesAdapter*>(s)->impl->count();
        } catch (...) {
          return 0;
        }
      },
      [](void* s, uint32_t i, hlr_predicate_info* out) {
        return detail::guard<T>(s, "describe", [&](auto& inst) {
          require(out != nullptr, HLR_ERR_INVALID_ARGUMENT, "out is NULL");
          require(i < inst.impl->count(), HLR_ERR_INVALID_ARGUMENT,
                  "predicate " + std::to_string(i) + " out of range (" + std::to_string(inst.impl->count()) + ")");
          const PredicateInfo& p = inst.impl->describe(i);
          *out = hlr_predicate_info{sizeof(hlr_predicate_info), p.id.c_str(), p.text.c_str(),
                                    static_cast<uint32_t>(p.sources.size()), p.sources.data()};
        });
      },
      [](void* s, uint32_t batch, const double* obs, double* out) {
        return detail::guard<T>(s, "evaluate", [&](auto& inst) {
          require(obs && out, HLR_ERR_INVALID_ARGUMENT, "NULL argument");
          inst.impl->evaluate(batch, obs, out);
        });
      }};
};

template <class T>
struct PolicyAdapter : detail::Instance<T> {
  uint32_t blob_flags = 0;  // the flags the cached blob was made with
  void init() {}
  static hlr_status save(void* s, uint32_t flags, uint8_t* buf, uint64_t cap, uint64_t* size) {
    hlr_status st = HLR_OK;
    hlr_status g = detail::guard<T>(s, "save", [&](auto& inst) {
      auto* a = static_cast<PolicyAdapter*>(s);
      // Serialise once per two-call pair: the second call copies the cached blob (if it was made
      // with the same flags: a size query without the replay must not answer a call with it).
      if (!buf || inst.blob.empty() || cap < inst.blob.size() || a->blob_flags != flags) {
        inst.blob = inst.impl->save(flags);
        a->blob_flags = flags;
      }
      st = detail::copy_out(inst.blob.data(), inst.blob.size(), buf, cap, size);
      if (st == HLR_OK) inst.blob.clear();
    });
    return g != HLR_OK ? g : st;
  }
  static constexpr hlr_policy_api api = {
      sizeof(hlr_policy_api),
      [](void* s) { delete static_cast<PolicyAdapter*>(s); },
      [](void* s) { return detail::last_error_of(static_cast<PolicyAdapter*>(s)->error); },
      [](void* s, const hlr_box* o, const hlr_box* a, uint64_t seed) {
        return detail::guard<T>(s, "bind", [&](auto& inst) {
          require(o && a, HLR_ERR_INVALID_ARGUMENT, "space is NULL");
          inst.impl->bind(Box(*o), Box(*a), seed);
        });
      },
      [](void* s, uint32_t batch, const double* obs, uint32_t explore, double* action) {
        return detail::guard<T>(s, "act", [&](auto& inst) {
          require(obs && action, HLR_ERR_INVALID_ARGUMENT, "NULL argument");
          inst.impl->act(batch, obs, explore != 0, action);
        });
      },
      [](void* s, const double* o, const double* a, double r, const double* o2, uint32_t term) {
        return detail::guard<T>(s, "observe", [&](auto& inst) {
          require(o && a && o2, HLR_ERR_INVALID_ARGUMENT, "NULL argument");
          require(std::isfinite(r), HLR_ERR_NUMERIC, "reward is not finite");
          inst.impl->observe(o, a, r, o2, term != 0);
        });
      },
      [](void* s) { return detail::guard<T>(s, "episode_start", [&](auto& inst) { inst.impl->episode_start(); }); },
      [](void* s, uint32_t n, hlr_policy_stats* out) {
        return detail::guard<T>(s, "update", [&](auto& inst) {
          hlr_policy_stats st = inst.impl->update(n);
          st.struct_size = sizeof(hlr_policy_stats);
          if (out) *out = st;
        });
      },
      &save,
      [](void* s, const uint8_t* buf, uint64_t size) {
        return detail::guard<T>(s, "load", [&](auto& inst) {
          require(buf != nullptr && size > 0, HLR_ERR_CORRUPT, "state blob is empty");
          inst.impl->load(buf, size);
        });
      }};
};

template <class T>
struct PlannerAdapter : detail::Instance<T> {
  void init() {}
  static hlr_status explain(void* s, uint32_t option, uint32_t* idx, uint32_t cap, uint32_t* count,
                            char* formula, uint64_t fcap, uint64_t* fsize) {
    hlr_status st = HLR_OK;
    hlr_status g = detail::guard<T>(s, "explain", [&](auto& inst) {
      Explanation e = inst.impl->explain(option);
      if (count) *count = static_cast<uint32_t>(e.indices.size());
      if (idx)
        for (size_t i = 0; i < e.indices.size() && i < cap; ++i) idx[i] = e.indices[i];
      if (e.indices.size() > cap) st = HLR_ERR_BUFFER_TOO_SMALL;
      uint64_t n = e.formula.size() + 1;
      if (fsize) *fsize = n;
      if (formula && fcap >= n)
        std::memcpy(formula, e.formula.c_str(), n);
      else if (formula || fcap)
        st = HLR_ERR_BUFFER_TOO_SMALL;
    });
    return g != HLR_OK ? g : st;
  }
  static hlr_status save(void* s, uint8_t* buf, uint64_t cap, uint64_t* size) {
    hlr_status st = HLR_OK;
    hlr_status g = detail::guard<T>(s, "save", [&](auto& inst) {
      if (!buf || inst.blob.empty() || cap < inst.blob.size()) inst.blob = inst.impl->save();
      st = detail::copy_out(inst.blob.data(), inst.blob.size(), buf, cap, size);
      if (st == HLR_OK) inst.blob.clear();
    });
    return g != HLR_OK ? g : st;
  }
  static constexpr hlr_planner_api api = {
      sizeof(hlr_planner_api),
      [](void* s) { delete static_cast<PlannerAdapter*>(s); },
      [](void* s) { return detail::last_error_of(static_cast<PlannerAdapter*>(s)->error); },
      [](void* s, uint32_t inputs, uint32_t options, uint64_t seed) {
        return detail::guard<T>(s, "bind", [&](auto& inst) {
          require(inputs > 0 && options > 0, HLR_ERR_INVALID_ARGUMENT, "inputs and options must be > 0");
          inst.impl->bind(inputs, options, seed);
        });
      },
      [](void* s, hlr_planner_params* out) {
        return detail::guard<T>(s, "params", [&](auto& inst) {
          require(out != nullptr, HLR_ERR_INVALID_ARGUMENT, "out is NULL");
          *out = inst.impl->params();
          out->struct_size = sizeof(hlr_planner_params);
        });
      },
      [](void* s, uint32_t batch, const double* preds, uint32_t train, uint64_t seed, double* logits) {
        return detail::guard<T>(s, "forward", [&](auto& inst) {
          require(preds && logits, HLR_ERR_INVALID_ARGUMENT, "NULL argument");
          inst.impl->forward(batch, preds, train != 0, seed, logits);
        });
      },
      [](void* s, const double* dlogits) {
        return detail::guard<T>(s, "backward", [&](auto& inst) {
          require(dlogits != nullptr, HLR_ERR_INVALID_ARGUMENT, "dlogits is NULL");
          inst.impl->backward(dlogits);
        });
      },
      [](void* s, uint32_t event, uint32_t ok, hlr_planner_schedule* out) {
        return detail::guard<T>(s, "schedule", [&](auto& inst) {
          hlr_planner_schedule st = inst.impl->schedule(event, ok != 0);
          st.struct_size = sizeof(hlr_planner_schedule);
          if (out) *out = st;
        });
      },
      &explain, &save,
      [](void* s, const uint8_t* buf, uint64_t size) {
        return detail::guard<T>(s, "load", [&](auto& inst) {
          require(buf != nullptr && size > 0, HLR_ERR_CORRUPT, "state blob is empty");
          inst.impl->load(buf, size);
        });
      }};
};

// ---------------------------------------------------------------- component descriptors

// A component descriptor and what its config keys mean (the entry's config_docs).
struct Component {
  hlr_component component;
  const char* docs = nullptr;
};

template <class T, template <class> class Adapter, uint32_t Kind>
struct ComponentOf {
  static inline const char* id = nullptr;
  static inline const char* defaults = nullptr;
  static hlr_status create(const char* config, const hlr_host* host, void** self, char* err,
                           uint32_t cap) noexcept {
    return detail::create<T, Adapter<T>>(id, defaults, config, host, self, err, cap);
  }
  static Component make(const char* id_, const char* description, const char* defaults_, const char* docs) {
    id = id_;
    defaults = defaults_;
    return {hlr_component{sizeof(hlr_component), Kind, id_, description, defaults_, &create, &Adapter<T>::api}, docs};
  }
};

// `docs`: what each config key means, a JSON object from key path to one line (or nullptr).
template <class T>
Component env_component(const char* id, const char* description, const char* defaults, const char* docs = nullptr) {
  return ComponentOf<T, EnvAdapter, HLR_KIND_ENV>::make(id, description, defaults, docs);
}
template <class T>
Component predicates_component(const char* id, const char* description, const char* defaults,
                               const char* docs = nullptr) {
  return ComponentOf<T, PredicatesAdapter, HLR_KIND_PREDICATES>::make(id, description, defaults, docs);
}
template <class T>
Component policy_component(const char* id, const char* description, const char* defaults, const char* docs = nullptr) {
  return ComponentOf<T, PolicyAdapter, HLR_KIND_POLICY>::make(id, description, defaults, docs);
}
template <class T>
Component planner_component(const char* id, const char* description, const char* defaults, const char* docs = nullptr) {
  return ComponentOf<T, PlannerAdapter, HLR_KIND_PLANNER>::make(id, description, defaults, docs);
}

// The entry's two parallel tables, from the plugin's array of Component.
template <size_t N>
struct PluginTables {
  hlr_component components[N];
  const char* docs[N];
  explicit PluginTables(const Component (&in)[N]) {
    for (size_t i = 0; i < N; ++i) components[i] = in[i].component, docs[i] = in[i].docs;
  }
};

}  // namespace hilorl::sdk

// Define the exported entry of a plugin from a static array of hilorl::sdk::Component.
#define HLR_SDK_PLUGIN(NAME, VERSION, COMPONENTS)                                                          \
  static const hilorl::sdk::PluginTables<sizeof(COMPONENTS) / sizeof((COMPONENTS)[0])> hlr_sdk_tables{COMPONENTS}; \
  extern "C" HLR_EXPORT const hlr_plugin hlr_plugin_entry;                                                \
  extern "C" HLR_EXPORT const hlr_plugin hlr_plugin_entry = {                                             \
      sizeof(hlr_plugin), HLR_ABI_VERSION_INIT, NAME, VERSION, nullptr, nullptr,                           \
      static_cast<uint32_t>(sizeof(COMPONENTS) / sizeof((COMPONENTS)[0])), hlr_sdk_tables.components,       \
      hlr_sdk_tables.docs};

#endif
