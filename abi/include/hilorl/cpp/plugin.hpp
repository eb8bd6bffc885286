// hilorl ABI: a header-only C++ helper that turns a plain C++ class into a component's C tables.
//
//   class MyEnv : public hilorl::sdk::Env { ... };           // a plain class
//   static const hlr_component kComponents[] = {
//       hilorl::sdk::env_component<MyEnv>("env.mine", "What it is.", kMyDefaults)};
//   HLR_SDK_PLUGIN("my-plugin", "0.1.0", kComponents)
//
// Every exception is caught at the boundary and becomes a status plus the instance's last-error
// message. Configs are validated against the component's defaults: invalid JSON and unknown keys
// are errors that name the key and suggest the closest known one. The env adapter also enforces
// the env contract once for every environment: reset before step, no step after the episode
// ended, NaN / Inf actions rejected, actions clipped to the bounds, truncation at
// max_episode_steps, and observations and rewards checked finite.
#ifndef HILORL_CPP_PLUGIN_HPP
#define HILORL_CPP_PLUGIN_HPP

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <initializer_list>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <unordered_set>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "hilorl/plugin.h"

namespace hilorl::sdk {

using json = nlohmann::json;

// Throw this to choose the status code; any other exception becomes HLR_ERR_INTERNAL.
struct Error : std::runtime_error {
  hlr_status status;
  Error(hlr_status s, const std::string& what) : std::runtime_error(what), status(s) {}
};

inline void require(bool ok, hlr_status status, const std::string& what) {
  if (!ok) throw Error(status, what);
}
// For literals: builds no std::string unless the check fails (the step / act paths must not
// allocate).
inline void require(bool ok, hlr_status status, const char* what) {
  if (!ok) throw Error(status, what);
}

// Levenshtein distance, for "did you mean" suggestions.
inline size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diag = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

// The known key closest to `key`, or "" when nothing is reasonably close.
inline std::string closest_key(const std::string& key, const json& known) {
  std::string best;
  size_t best_d = std::max<size_t>(3, key.size() / 2) + 1;
  for (auto it = known.begin(); it != known.end(); ++it) {
    size_t d = edit_distance(key, it.key());
    if (d < best_d) best_d = d, best = it.key();
  }
  return best;
}

// `text` as it may be echoed in an error message: at most `max` bytes (cut at a UTF-8 character
// boundary, "..." appended) with control characters written as \xNN, so that an error never
// repeats a large input or prints raw control bytes.
inline std::string excerpt(std::string_view text, size_t max = 64) {
  std::string out;
  size_t i = 0;
  for (; i < text.size() && out.size() < max; ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c < 0x20 || c == 0x7f) {
      char hex[5];
      std::snprintf(hex, sizeof hex, "\\x%02x", c);
      out += hex;
    } else {
      out += static_cast<char>(c);
    }
  }
  if (i < text.size()) {
    // Drop a multi-byte character the cut may have split.
    while (!out.empty() && (static_cast<unsigned char>(out.back()) & 0xC0) == 0x80) out.pop_back();
    if (!out.empty() && static_cast<unsigned char>(out.back()) >= 0xC0) out.pop_back();
    out += "...";
  }
  return out;
}
// A JSON value as it may be echoed in an error message (invalid UTF-8 replaced, not thrown on).
inline std::string excerpt_value(const json& v, size_t max = 64) {
  return excerpt(v.dump(-1, ' ', false, json::error_handler_t::replace), max);
}

// Deeper nesting than any config needs is an error: it also bounds the recursion of dumping or
// comparing a parsed value.
constexpr int kMaxConfigDepth = 64;

// A config document that is not JSON at all; parse_config's other errors (a duplicate key, too
// deep, a number out of range, a NUL byte) throw the plain Error.
struct SyntaxError : Error {
  using Error::Error;
};

// Parse a config document strictly, every error naming `where` and, inside the document, the key
// path: JSON text without NUL bytes (the JSON library stops reading at one and a C string ends
// there, so what follows would be dropped silently), no key twice in one object (the library
// would keep the last), at most kMaxConfigDepth levels of nesting, numbers within double's range.
inline json parse_config(std::string_view text, const std::string& where) {
  if (size_t nul = text.find('\0'); nul != std::string_view::npos)
    throw Error(HLR_ERR_INVALID_ARGUMENT,
                where + ": NUL byte at byte offset " + std::to_string(nul) + " (a config is JSON text)");
  struct Frame {
    bool array;
    size_t index = 0;  // arrays: the element being read
    std::string key;   // objects: the key being read
    std::unordered_set<std::string> keys;
  };
  std::vector<Frame> frames;
  auto path = [&] {
    std::string p;
    for (const Frame& f : frames) {
      if (f.array)
        p += "[" + std::to_string(f.index) + "]";
      else if (!f.keys.empty())
        p += (p.empty() ? "" : ".") + f.key;
    }
    return p.empty() ? std::string("the top level") : "'" + excerpt(p, 120) + "'";
  };
  using Event = json::parse_event_t;
  json::parser_callback_t track = [&](int depth, Event event, json& parsed) {
    switch (event) {
      case Event::object_start:
      case Event::array_start:
        if (depth >= kMaxConfigDepth)
          throw Error(HLR_ERR_INVALID_ARGUMENT, where + ": nested deeper than " + std::to_string(kMaxConfigDepth) +
                                                    " levels at " + path());
        frames.push_back(Frame{event == Event::array_start, 0, {}, {}});
        break;
      case Event::key: {
        Frame& f = frames.back();
        f.key = parsed.get_ref<const std::string&>();
        if (!f.keys.insert(f.key).second) throw Error(HLR_ERR_INVALID_ARGUMENT, where + ": duplicate key " + path());
        break;
      }
      case Event::object_end:
      case Event::array_end:
        frames.pop_back();
        [[fallthrough]];
      case Event::value:
        if (!frames.empty() && frames.back().array) ++frames.back().index;
        break;
    }
    return true;
  };
  try {
    return json::parse(text.begin(), text.end(), track);
  } catch (const json::parse_error& e) {
    // "[json.exception.parse_error.101] parse error at line 1, column 9: ...; last read: '<token>'"
    std::string why = e.what();
    if (size_t p = why.find("] "); p != std::string::npos) why.erase(0, p + 2);
    const std::string last = "; last read: '";
    if (size_t p = why.find(last); p != std::string::npos && why.back() == '\'') {
      const size_t from = p + last.size();
      why = why.substr(0, from) + excerpt(std::string_view(why).substr(from, why.size() - 1 - from), 40) + "'";
    }
    throw SyntaxError(HLR_ERR_INVALID_ARGUMENT, where + ": not valid JSON (" + (frames.empty() ? "" : "in " + path() + ", ") +
                                                    "byte " + std::to_string(e.byte) + "): " + excerpt(why, 320));
  } catch (const json::out_of_range& e) {
    // 406 "number overflow parsing '<token>'": the only range error the parser raises.
    std::string why = e.what();
    const size_t open = why.find('\''), close = why.rfind('\'');
    const std::string token = open < close ? why.substr(open + 1, close - open - 1) : why;
    throw Error(HLR_ERR_INVALID_ARGUMENT,
                where + ": the number at " + path() + " is out of range (beyond +-1.8e308): " + excerpt(token, 40));
  }
}

// Merge `user` over `defaults`, rejecting keys the defaults do not have. A non-empty object in
// the defaults is checked recursively; an empty object or any other value is replaced whole.
inline void merge_config(json& defaults, const json& user, const std::string& where) {
  if (!user.is_object())
    throw Error(HLR_ERR_INVALID_ARGUMENT, where + ": config must be a JSON object, got " +
                                              std::string(user.type_name()));
  for (auto it = user.begin(); it != user.end(); ++it) {
    const std::string path = where + "." + it.key();
    if (!defaults.contains(it.key())) {
      std::string msg = "unknown config key '" + excerpt(path, 120) + "'";
      std::string near = closest_key(it.key(), defaults);
      if (!near.empty()) msg += " (did you mean '" + near + "'?)";
      throw Error(HLR_ERR_INVALID_ARGUMENT, msg);
    }
    json& slot = defaults[it.key()];
    if (slot.is_object() && !slot.empty() && it.value().is_object())
      merge_config(slot, it.value(), path);
    else
      slot = it.value();
  }
}

// A component's resolved configuration: defaults with the user's values merged in.
class Config {
 public:
  // `user_json` "" means the defaults (as "{}" does).
  Config(std::string_view user_json, const char* defaults_json, std::string component_id)
      : id_(std::move(component_id)) {
    values_ = parse_config(defaults_json ? defaults_json : "{}", id_ + ": the plugin's default config");
    const json user = parse_config(user_json.empty() ? "{}" : user_json, id_ + ": config");
    merge_config(values_, user, id_);
  }
  Config(const char* user_json, const char* defaults_json, std::string component_id)
      : Config(std::string_view(user_json ? user_json : ""), defaults_json, std::move(component_id)) {}
  const json& json_value() const { return values_; }
  const std::string& id() const { return id_; }
  // A typed value; a wrong type is an error that names the key.
  template <class T>
  T get(const std::string& key) const {
    try {
      return values_.at(key).get<T>();
    } catch (const json::exception& e) {
      throw Error(HLR_ERR_INVALID_ARGUMENT, id_ + "." + key + ": " + e.what());
    }
  }
  const json& at(const std::string& key) const { return values_.at(key); }
  // A string key that names one of `options`, mapped to its value; anything else is an error
  // that names the key and lists the options: c.choice("noise", {{"gaussian", N::g}, {"ou", N::ou}}).
  template <class T>
  T choice(const std::string& key, std::initializer_list<std::pair<const char*, T>> options) const {
    const json& j = values_.at(key);
    std::string list;
    for (const auto& o : options) list += std::string(list.empty() ? "" : ", ") + "\"" + o.first + "\"";
    if (j.is_string())
      for (const auto& o : options)
        if (j.get<std::string>() == o.first) return o.second;
    throw Error(HLR_ERR_INVALID_ARGUMENT, id_ + "." + key + ": " + excerpt_value(j) + " is not one of " + list);
  }

 private:
  std::string id_;
  json values_;
};

// The host's services, wrapped.
class Host {
 public:
  explicit Host(const hlr_host* h) : h_(h) {}
  void log(uint32_t level, const char* source, const std::string& msg) const {
    if (h_ && h_->log) h_->log(h_->ctx, level, source, msg.c_str());
  }
  const hlr_host* raw() const { return h_; }

 private:
  const hlr_host* h_;
};

// A box space that owns its arrays and hands out a C view.
struct Box {
  std::vector<double> low, high;
  std::vector<std::string> names;
  Box() = default;
  Box(std::vector<double> lo, std::vector<double> hi, std::vector<std::string> nm)
      : low(std::move(lo)), high(std::move(hi)), names(std::move(nm)) {
    if (low.size() != high.size() || low.size() != names.size())
      throw Error(HLR_ERR_INTERNAL, "Box: low, high and names differ in size");
  }
  explicit Box(const hlr_box& b) {
    for (uint32_t i = 0; i < b.dim; ++i) {
      low.push_back(b.low[i]);
      high.push_back(b.high[i]);
      names.emplace_back(b.names && b.names[i] ? b.names[i] : "x" + std::to_string(i));
    }
  }
  uint32_t dim() const { return static_cast<uint32_t>(low.size()); }
  // The view points into this Box (and into `ptrs`, which must outlive the view).
  hlr_box view(std::vector<const char*>& ptrs) const {
    ptrs.clear();
    for (const auto& n : names) ptrs.push_back(n.c_str());
    return hlr_box{sizeof(hlr_box), dim(), low.data(), high.data(), ptrs.data()};
  }
};

// ---------------------------------------------------------------- component interfaces

struct SkillInfo {
  std::string name, description;
};

struct EnvSpec {
  Box observation, action;
  uint32_t max_episode_steps = 0;
  uint32_t flags = 0;
  std::vector<std::string> metric_names;
  std::vector<SkillInfo> skills;
  std::string default_predicates_json;  // "" = none
  std::string success_metric;           // "" = none
};

struct StepResult {
  double reward = 0;
  bool terminated = false;
  bool truncated = false;
};

class Env {
 public:
  virtual ~Env() = default;
  virtual EnvSpec spec() const = 0;  // called once, right after construction
  virtual void reset(uint64_t seed, double* obs) = 0;
  // `action` is finite and within the bounds (the adapter checks and clips).
  virtual StepResult step(const double* action, double* obs) = 0;
  virtual void metrics(double* out) const = 0;
  virtual void skill_reset(uint32_t, uint64_t, double*) {
    throw Error(HLR_ERR_UNSUPPORTED, "this environment has no skills");
  }
  virtual void skill_status(uint32_t, double*, uint32_t*) const {
    throw Error(HLR_ERR_UNSUPPORTED, "this environment has no skills");
  }
  // Initiation sets (set HLR_ENV_HAS_INITIATION in the spec): out[k] = whether skill k may start
  // in the current state; at least one must (the host and the conformance kit check it).
  virtual void skill_available(bool*) const {
    throw Error(HLR_ERR_UNSUPPORTED, "this environment declares no initiation sets");
  }
  virtual std::vector<uint8_t> save_state() const {
    throw Error(HLR_ERR_UNSUPPORTED, "save_state is not supported");
  }
  virtual void restore_state(const uint8_t*, uint64_t) {
    throw Error(HLR_ERR_UNSUPPORTED, "restore_state is not supported");
  }
  virtual std::string render_svg() const { throw Error(HLR_ERR_UNSUPPORTED, "render is not supported"); }
  // Steps taken in the current episode, maintained by the adapter (for envs that need it).
  uint32_t elapsed_steps() const { return elapsed_; }

 private:
  template <class T>
  friend struct EnvAdapter;
  uint32_t elapsed_ = 0;
};

struct PredicateInfo {
  std::string id, text;
  std::vector<uint32_t> sources;
};

class Predicates {
 public:
  virtual ~Predicates() = default;
  virtual void bind(const Box& observation) = 0;
  virtual uint32_t count() const = 0;
  virtual const PredicateInfo& describe(uint32_t i) const = 0;
  virtual void evaluate(uint32_t batch, const double* obs, double* out) = 0;
};

class Policy {
 public:
  virtual ~Policy() = default;
  virtual void bind(const Box& observation, const Box& action, uint64_t seed) = 0;
  virtual void act(uint32_t batch, const double* obs, bool explore, double* action) = 0;
  virtual void observe(const double* obs, const double* action, double reward,
                       const double* next_obs, bool terminated) = 0;
  virtual void episode_start() {}
  virtual hlr_policy_stats update(uint32_t n) = 0;
  virtual std::vector<uint8_t> save(uint32_t flags) const = 0;
  virtual void load(const uint8_t* data, uint64_t size) = 0;
};

struct Explanation {
  std::vector<uint32_t> indices;
  std::string formula;
};

// The argument checks every planner makes: a batch of predicates is truth values (NaN is a
// numeric error), an option index is in range.
inline void check_truth_values(const double* preds, uint32_t batch, uint32_t inputs) {
  const size_t n = static_cast<size_t>(batch) * inputs;
  for (size_t i = 0; i < n; ++i)
    if (!(preds[i] >= 0.0 && preds[i] <= 1.0))
      throw Error(std::isfinite(preds[i]) ? HLR_ERR_INVALID_ARGUMENT : HLR_ERR_NUMERIC,
                  "preds[" + std::to_string(i / inputs) + "][" + std::to_string(i % inputs) + "] = " +
                      std::to_string(preds[i]) + " is not a truth value in [0, 1]");
}
inline void check_option(uint32_t option, uint32_t options) {
  if (option >= options)
    throw Error(HLR_ERR_INVALID_ARGUMENT,
                "option " + std::to_string(option) + " out of range (" + std::to_string(options) + " options)");
}
// The schedule of a planner without annealing: epochs change nothing, restarts are counted.
inline hlr_planner_schedule count_restarts(uint32_t event, uint32_t& restarts) {
  if (event == HLR_SCHEDULE_RESTART)
    ++restarts;
  else if (event != HLR_SCHEDULE_EPOCH)
    throw Error(HLR_ERR_INVALID_ARGUMENT, "unknown schedule event " + std::to_string(event));
  return hlr_planner_schedule{sizeof(hlr_planner_schedule), 1.0, 0.0, 0.0, restarts};
}

class Planner {
 public:
  virtual ~Planner() = default;
  virtual void bind(uint32_t inputs, uint32_t options, uint64_t seed) = 0;
  virtual hlr_planner_params params() = 0;
  virtual void forward(uint32_t batch, const double* preds, bool train, uint64_t noise_seed,
                       double* logits) = 0;
  virtual void backward(const double* dlogits) = 0;
  virtual hlr_planner_schedule schedule(uint32_t event, bool succeeded) = 0;
  virtual Explanation explain(uint32_t option) const = 0;
  virtual std::vector<uint8_t> save() const = 0;
  virtual void load(const uint8_t* data, uint64_t size) = 0;
};

// ---------------------------------------------------------------- the boundary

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
    c_spec.flags = spec.flags;
    for (const auto& m : spec.metric_names) metric_ptrs.push_back(m.c_str());
    c_spec.metric_count = static_cast<uint32_t>(metric_ptrs.size());
    c_spec.metric_names = metric_ptrs.data();
    for (const auto& s : spec.skills)
      skill_infos.push_back(hlr_skill_info{sizeof(hlr_skill_info), s.name.c_str(), s.description.c_str()});
    c_spec.skill_count = static_cast<uint32_t>(skill_infos.size());
    c_spec.skills = skill_infos.data();
    c_spec.default_predicates_json =
        spec.default_predicates_json.empty() ? nullptr : spec.default_predicates_json.c_str();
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
      auto* a = static_cast<EnvAdapter*>(s);
      uint32_t n = std::min<uint32_t>(out->struct_size ? out->struct_size : sizeof(hlr_env_spec),
                                      sizeof(hlr_env_spec));
      std::memcpy(out, &a->c_spec, n);
      out->struct_size = n;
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

  static constexpr hlr_env_api api = {
      sizeof(hlr_env_api),
      [](void* s) { delete static_cast<EnvAdapter*>(s); },
      [](void* s) { return detail::last_error_of(static_cast<EnvAdapter*>(s)->error); },
      &get_spec, &reset, &step, &metrics, &skill_reset, &skill_status,
      &save_state, &restore_state, &render_svg, &skill_available};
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

template <class T, template <class> class Adapter, uint32_t Kind>
struct ComponentOf {
  static inline const char* id = nullptr;
  static inline const char* defaults = nullptr;
  static hlr_status create(const char* config, const hlr_host* host, void** self, char* err,
                           uint32_t cap) noexcept {
    return detail::create<T, Adapter<T>>(id, defaults, config, host, self, err, cap);
  }
  static hlr_component make(const char* id_, const char* description, const char* defaults_) {
    id = id_;
    defaults = defaults_;
    return hlr_component{sizeof(hlr_component), Kind, id_, description, defaults_, &create,
                         &Adapter<T>::api};
  }
};

template <class T>
hlr_component env_component(const char* id, const char* description, const char* defaults) {
  return ComponentOf<T, EnvAdapter, HLR_KIND_ENV>::make(id, description, defaults);
}
template <class T>
hlr_component predicates_component(const char* id, const char* description, const char* defaults) {
  return ComponentOf<T, PredicatesAdapter, HLR_KIND_PREDICATES>::make(id, description, defaults);
}
template <class T>
hlr_component policy_component(const char* id, const char* description, const char* defaults) {
  return ComponentOf<T, PolicyAdapter, HLR_KIND_POLICY>::make(id, description, defaults);
}
template <class T>
hlr_component planner_component(const char* id, const char* description, const char* defaults) {
  return ComponentOf<T, PlannerAdapter, HLR_KIND_PLANNER>::make(id, description, defaults);
}

// ---------------------------------------------------------------- small serialisation helpers

// Append-only byte writer and a bounds-checked reader for save blobs: a truncated blob throws
// HLR_ERR_CORRUPT instead of reading past the end.
// A sealed blob ends in the FNV-1a 64 checksum of everything before it (Writer::seal,
// Reader::sealed), so a flipped byte or a cut is an error rather than a silently wrong state.

inline uint64_t fnv1a(const uint8_t* p, size_t n) {
  uint64_t h = 0xcbf29ce484222325ull;
  for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 0x100000001b3ull;
  return h;
}

class Writer {
 public:
  template <class V>
  void put(const V& v) {
    static_assert(std::is_trivially_copyable_v<V>);
    const auto* p = reinterpret_cast<const uint8_t*>(&v);
    bytes.insert(bytes.end(), p, p + sizeof(V));
  }
  template <class V>
  void put_vector(const std::vector<V>& v) {
    put<uint64_t>(v.size());
    const auto* p = reinterpret_cast<const uint8_t*>(v.data());
    bytes.insert(bytes.end(), p, p + v.size() * sizeof(V));
  }
  void put_string(const std::string& s) {
    put<uint64_t>(s.size());
    bytes.insert(bytes.end(), s.begin(), s.end());
  }
  // Append the checksum; the blob is complete.
  void seal() { put(fnv1a(bytes.data(), bytes.size())); }
  std::vector<uint8_t> bytes;
};

class Reader {
 public:
  Reader(const uint8_t* data, uint64_t size, std::string what) : p_(data), end_(data + size), what_(std::move(what)) {}
  // A reader over a sealed blob's body. expect_magic checks the checksum after the magic and
  // before the version: a foreign blob says "bad magic", a damaged one (its version field too)
  // "checksum mismatch", an intact one of another format version says so.
  static Reader sealed(const uint8_t* data, uint64_t size, std::string what) {
    if (!data || size < 8) return Reader(data, 0, std::move(what));  // expect_magic reports "truncated"
    uint64_t sum;
    std::memcpy(&sum, data + size - 8, 8);
    Reader r(data, size - 8, std::move(what));
    r.seal_ok_ = fnv1a(data, size - 8) == sum;
    return r;
  }
  template <class V>
  V get() {
    need(sizeof(V));
    V v;
    std::memcpy(&v, p_, sizeof(V));
    p_ += sizeof(V);
    return v;
  }
  template <class V>
  std::vector<V> get_vector(uint64_t max_count = UINT64_MAX) {
    uint64_t n = get<uint64_t>();
    if (n > max_count || n > static_cast<uint64_t>(end_ - p_) / sizeof(V)) fail("array length out of range");
    std::vector<V> v(n);
    if (n) std::memcpy(v.data(), p_, n * sizeof(V));
    p_ += n * sizeof(V);
    return v;
  }
  std::string get_string() {
    uint64_t n = get<uint64_t>();
    if (n > static_cast<uint64_t>(end_ - p_)) fail("string length out of range");
    std::string s(reinterpret_cast<const char*>(p_), n);
    p_ += n;
    return s;
  }
  void expect_magic(uint32_t magic, uint32_t version) {
    if (get<uint32_t>() != magic) fail("not a blob of this component (bad magic)");
    uint32_t v = get<uint32_t>();
    if (!seal_ok_) fail("checksum mismatch (the blob is truncated or corrupted)");
    if (v != version) fail("unsupported format version " + std::to_string(v) + " (expected " + std::to_string(version) + ")");
  }
  bool at_end() const { return p_ == end_; }
  void expect_end() {
    if (!at_end()) fail("trailing bytes after the state");
  }
  [[noreturn]] void fail(const std::string& why) const { throw Error(HLR_ERR_CORRUPT, what_ + ": " + why); }

 private:
  void need(size_t n) {
    if (static_cast<size_t>(end_ - p_) < n) fail("truncated");
  }
  const uint8_t* p_;
  const uint8_t* end_;
  std::string what_;
  bool seal_ok_ = true;  // false: a sealed blob whose checksum does not match
};

}  // namespace hilorl::sdk

// Define the exported entry of a plugin from a static array of hlr_component.
#define HLR_SDK_PLUGIN(NAME, VERSION, COMPONENTS)                                       \
  extern "C" HLR_EXPORT const hlr_plugin hlr_plugin_entry;                             \
  extern "C" HLR_EXPORT const hlr_plugin hlr_plugin_entry = {                          \
      sizeof(hlr_plugin), HLR_ABI_VERSION_INIT, NAME, VERSION, nullptr, nullptr,        \
      static_cast<uint32_t>(sizeof(COMPONENTS) / sizeof((COMPONENTS)[0])), COMPONENTS};

#endif
