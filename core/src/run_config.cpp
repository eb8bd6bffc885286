#include "hilorl/core/run_config.hpp"

#include <algorithm>
#include <limits>
#include <fstream>
#include <sstream>

#include "hilorl/core/error.hpp"
#include "hilorl/cpp/config.hpp"

namespace hilorl {

// Empty objects ({}) are free-form: a component's own config, validated by the component.
const json& run_defaults() {
  static const json d = json::parse(R"({
    "seed": 0,
    "workers": 1,
    "env": {"id": "env.waypoints", "config": {}},
    "predicates": [{"id": "predicates.interval", "config": "env-default"}],
    "planner": {"id": "planner.dlm", "config": {}},
    "policy": {"id": "policy.ddpg", "config": {}},
    "options": {},
    "volley": 4,
    "volley_ends_at_done": false,
    "pretrain": {
      "steps": 20000,
      "episode_steps": 50,
      "eval_every": 2000,
      "eval_episodes": 20,
      "success": 0.9,
      "confirm_episodes": 0,
      "updates_per_step": 1,
      "keep_best": false,
      "restarts": 1,
      "restart_episodes": 100,
      "handover": {},
      "handover_share": 0.5,
      "fine_tune": false
    },
    "planner_training": {"epochs": 30, "episodes": 16, "select": {"episodes": 0, "every": 1, "by": "return", "at_most": {}, "at_least": {}, "restarts": 1}},
    "joint": {"epochs": 10, "episodes": 8, "alpha": 0.1, "updates_per_step": 1, "explore": true, "option_reward": "skill+env", "train_planner": true, "reset_replay": false,
              "select": {"episodes": 0, "every": 1, "by": "return", "at_most": {}, "at_least": {}, "restarts": 1}},
    "flat": {"steps": 20000, "eval_every": 5000, "updates_per_step": 1},
    "ppo": {
      "lr": 0.005,
      "critic_lr": 0.001,
      "weight_decay": 0.0,
      "clip": 0.2,
      "value_clip": 0.2,
      "epochs": 4,
      "minibatch": 64,
      "gamma": 0.99,
      "lambda": 0.9,
      "entropy": 0.01,
      "value_coef": 0.5,
      "max_grad_norm": 0.5,
      "critic_hidden": [64, 64],
      "success_threshold": 0.5,
      "ratio": "common_noise"
    },
    "eval": {"episodes": 100},
    "automaton": {"traces": 2000, "replay_episodes": 500, "max_rules": 12, "max_literals": 4}
  })");
  return d;
}

json env_preset(const std::string& env_id) {
  if (env_id == "env.waypoints")
    return json::parse(R"({
      "env": {"id": "env.waypoints"},
      "volley": 4,
      "pretrain": {"steps": 6000, "episode_steps": 40, "eval_every": 1000, "success": 0.9},
      "policy": {"config": {"actor_hidden": [64, 64], "critic_hidden": [64, 64], "batch_size": 128, "warmup_steps": 500, "gamma": 0.95}},
      "planner": {"config": {"depth": 2, "temperature_decay": 0.96, "temperature_min": 0.05, "restart_at_min": false}},
      "planner_training": {"epochs": 40, "episodes": 16},
      "joint": {"epochs": 5, "episodes": 8}
    })");
  if (env_id == "env.highway")
    return json::parse(R"({
      "env": {"id": "env.highway", "config": {"steering_mode": "lateral_speed", "normalize_reward": false, "collision_reward": -7,
                                            "right_lane_reward": 0, "merge_safe_braking": 4,
                                            "accelerate_headway": 1.0, "accelerate_holds_lane": true}},
      "volley": 3,
      "planner": {"config": {"depth": 7, "temperature_decay": 0.96, "temperature_min": 0.05, "restart_at_min": false}},
      "policy": {"config": {"actor_hidden": [64, 64], "critic_hidden": [64, 64], "batch_size": 128, "gamma": 0.99, "actor_lr": 0.0005, "critic_lr": 0.0005, "buffer_size": 50000}},
      "pretrain": {"steps": 150000, "episode_steps": 60, "eval_every": 3000, "success": 0.9, "restarts": 3},
      "planner_training": {"epochs": 60, "episodes": 32},
      "joint": {"epochs": 20, "episodes": 16, "reset_replay": true, "select": {"episodes": 500, "every": 20, "restarts": 4}},
      "eval": {"episodes": 500},
      "automaton": {"traces": 2000}
    })");
  if (env_id == "env.fetch_bullet" || env_id == "env.fetch_ode")
    return json::parse(R"({
      "env": {"id": ")" + env_id + R"(", "config": {"reward": "sparse", "chained_skill_starts": true}},
      "volley": 15,
      "volley_ends_at_done": true,
      "planner": {"config": {"depth": 3, "temperature_decay": 0.985, "temperature_min": 0.01, "restart_at_min": false}},
      "policy": {"config": {"actor_hidden": [64, 64], "critic_hidden": [64, 64], "batch_size": 128, "gamma": 0.95, "buffer_size": 200000}},
      "pretrain": {"steps": 40000, "episode_steps": 50, "eval_every": 2000, "eval_episodes": 50, "success": 0.98, "keep_best": true,
                   "confirm_episodes": 200, "handover": {"grab": ["approach"], "reach": ["approach", "grab"]}},
      "planner_training": {"epochs": 200, "episodes": 32},
      "joint": {"epochs": 20, "episodes": 16, "updates_per_step": 0, "select": {"episodes": 200, "every": 5}},
      "ppo": {"critic_lr": 0.01, "value_clip": 1000, "success_threshold": 0.2},
      "eval": {"episodes": 500},
      "automaton": {"traces": 1000}
    })");
  return json::object();
}

namespace {

const char* kind(const json& j) {
  if (j.is_boolean()) return "boolean";
  if (j.is_number()) return "number";
  if (j.is_string()) return "string";
  if (j.is_array()) return "list";
  if (j.is_object()) return "object";
  return "null";
}

// A value replacing a default must be of the default's kind; where the default is a whole
// number, a whole number, and where it is non-negative, a non-negative one.
void check_kind(const json& def, const json& value, const std::string& path) {
  auto fail = [&](const std::string& want) {
    throw Error("config key '" + sdk::excerpt(path, 120) + "': expected " + want + ", got " + sdk::excerpt_value(value));
  };
  const std::string want = kind(def);
  if (want != kind(value)) fail((want == "object" ? "an " : "a ") + want);
  if (def.is_number_integer() && !value.is_number_integer()) fail("a whole number");
  if (def.is_number_unsigned() && !value.is_number_unsigned()) fail("a whole number >= 0");
}

// "KEY+": [...] appends to the list KEY as merged so far (e.g. "predicates+" adds a generator to
// the environment's default stack without restating it). Keys are visited in sorted order, so a
// "KEY" beside it in the same document replaces the list first. False when `key` is no such key.
bool append_to_list(json& base, const std::string& key, const json& value, const std::string& path) {
  if (key.size() < 2 || key.back() != '+') return false;
  const std::string list = key.substr(0, key.size() - 1);
  if (!base.contains(list)) return false;
  if (!base[list].is_array())
    throw Error("config key '" + sdk::excerpt(path, 120) + "': '" + list + "' is not a list, so nothing can be appended to it");
  if (!value.is_array())
    throw Error("config key '" + sdk::excerpt(path, 120) + "': expected a list to append, got " + sdk::excerpt_value(value));
  for (const json& v : value) base[list].push_back(v);
  return true;
}

// Merge `over` into `base`: unknown keys are errors (named, with the closest known key); a
// component's "config" is merged deeply without checks (the component validates it) and is
// reset when the component's id changes; select's bounds are merged without checks too (the
// trainer checks them); lists and scalars are replaced, by values of the same kind.
void merge(json& base, const json& over, const std::string& where, bool free_form = false, bool top = true) {
  if (!over.is_object()) throw Error(where + ": expected a JSON object, got " + std::string(over.type_name()));
  // Another component in a slot: the config meant for the one it replaces does not apply.
  if (!free_form && over.contains("id") && base.contains("id") && base.contains("config") && over["id"] != base["id"])
    base["config"] = json::object();
  for (auto it = over.begin(); it != over.end(); ++it) {
    const std::string path = where + "." + it.key();
    if (!free_form && !base.contains(it.key()) && append_to_list(base, it.key(), it.value(), path)) continue;
    if (!free_form && !base.contains(it.key())) {
      std::string msg = "unknown config key '" + sdk::excerpt(path, 120) + "'";
      std::string near = sdk::closest_key(it.key(), base);
      if (!near.empty()) msg += " (did you mean '" + near + "'?)";
      throw Error(msg);
    }
    json& slot = base[it.key()];
    if (slot.is_object() && it.value().is_object()) {
      // Free-form: a component's config, select's bounds (metric names the trainer checks) and
      // the per-skill option policies (skill names the hierarchy checks).
      const bool free = it.key() == "config" || it.key() == "at_most" || it.key() == "at_least" || it.key() == "handover" ||
                        (top && it.key() == "options");
      merge(slot, it.value(), path, free_form || free, false);
    } else {
      if (!free_form) check_kind(slot, it.value(), path);
      slot = it.value();
    }
  }
}

json parse_set(const std::string& set) {
  // The config is written out as JSON, so its keys and values are UTF-8 text.
  try {
    (void)json(set).dump();
  } catch (const json::type_error&) {
    throw Error("--set '" + sdk::excerpt(set, 120) + "': not valid UTF-8 text");
  }
  size_t eq = set.find('=');
  if (eq == std::string::npos || eq == 0) throw Error("--set '" + sdk::excerpt(set, 120) + "': expected key=value");
  std::string path = set.substr(0, eq), text = set.substr(eq + 1);
  const std::string where = "--set '" + sdk::excerpt(path, 120) + "'";
  json value;
  try {
    value = parse_config(text, where);
  } catch (const ConfigSyntaxError&) {
    value = text;  // not JSON: the text itself
  }
  // "a.b.c" -> {"a": {"b": {"c": value}}}
  std::vector<std::string> keys;
  for (size_t start = 0;; ) {
    const size_t dot = path.find('.', start);
    keys.push_back(path.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
    if (keys.back().empty()) throw Error("--set '" + sdk::excerpt(set, 120) + "': empty key in '" + sdk::excerpt(path, 120) + "'");
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  if (keys.size() > static_cast<size_t>(sdk::kMaxConfigDepth))
    throw Error(where + ": the key path is deeper than " + std::to_string(sdk::kMaxConfigDepth) + " levels");
  json out = value;
  for (auto k = keys.rbegin(); k != keys.rend(); ++k) out = json{{*k, std::move(out)}};
  return out;
}

json parse_file(const std::string& file_json, const std::string& where) {
  if (file_json.empty()) return json::object();  // no file
  return parse_config(file_json, where);
}

// The environment id a config document names ("" when it names none).
std::string env_id_in(const json& j, const std::string& where) {
  if (!j.is_object() || !j.contains("env") || !j["env"].is_object() || !j["env"].contains("id")) return "";
  const json& id = j["env"]["id"];
  if (!id.is_string()) throw Error("config key '" + where + ".env.id': expected a string, got " + sdk::excerpt_value(id));
  return id.get<std::string>();
}

// The allowed values of the keys whose kind alone does not say (check_kind has vetted kinds and
// signs); a value outside is an error naming the key, the value and the range, before any work.
struct Range {
  const char* key;  // a path; "*" stands for each element of a list
  double low, high;
  bool low_open = false;  // (low, high] instead of [low, high]
};
constexpr double kInf = std::numeric_limits<double>::infinity();
const Range kRanges[] = {
    {"workers", 1, kInf}, {"volley", 1, kInf},
    {"pretrain.episode_steps", 1, kInf}, {"pretrain.eval_every", 1, kInf}, {"pretrain.eval_episodes", 1, kInf},
    {"pretrain.success", 0, kInf}, {"pretrain.updates_per_step", 1, kInf}, {"pretrain.restarts", 1, kInf},
    {"pretrain.handover_share", 0, 1}, {"pretrain.confirm_episodes", 0, kInf},
    {"planner_training.episodes", 1, kInf}, {"joint.episodes", 1, kInf}, {"joint.alpha", 0, kInf},
    {"planner_training.select.every", 1, kInf}, {"planner_training.select.restarts", 1, kInf},
    {"joint.select.every", 1, kInf}, {"joint.select.restarts", 1, kInf},
    {"flat.steps", 1, kInf}, {"flat.eval_every", 1, kInf}, {"flat.updates_per_step", 1, kInf},
    {"ppo.lr", 0, kInf, true}, {"ppo.critic_lr", 0, kInf, true}, {"ppo.weight_decay", 0, kInf},
    {"ppo.clip", 0, kInf, true}, {"ppo.value_clip", 0, kInf, true}, {"ppo.epochs", 1, kInf}, {"ppo.minibatch", 1, kInf},
    {"ppo.gamma", 0, 1}, {"ppo.lambda", 0, 1}, {"ppo.entropy", 0, kInf}, {"ppo.value_coef", 0, kInf},
    {"ppo.max_grad_norm", 0, kInf}, {"ppo.critic_hidden.*", 1, 65536}, {"ppo.success_threshold", 0, 1},
    {"eval.episodes", 1, kInf}, {"automaton.traces", 1, kInf}, {"automaton.replay_episodes", 1, kInf},
    {"automaton.max_rules", 1, kInf}, {"automaton.max_literals", 1, kInf},
};
struct Choice {
  const char* key;
  std::vector<const char*> values;
};
const Choice kChoices[] = {
    {"joint.option_reward", {"env", "skill+env"}},
    {"ppo.ratio", {"common_noise", "collected"}},
};

const json& at_path(const json& cfg, const std::string& path) {
  const json* j = &cfg;
  size_t start = 0;
  while (start < path.size()) {
    size_t dot = std::min(path.find('.', start), path.size());
    j = &j->at(path.substr(start, dot - start));
    start = dot + 1;
  }
  return *j;
}

std::string range_text(const Range& r) {
  const auto num = [](double v) {
    std::ostringstream s;
    s << v;
    return s.str();
  };
  if (r.high == kInf) return (r.low_open ? "> " : ">= ") + num(r.low);
  return std::string(r.low_open ? "(" : "[") + num(r.low) + ", " + num(r.high) + "]";
}

void check_range(const Range& r, const std::string& key, const json& v) {
  const double x = v.get<double>();
  const bool ok = (r.low_open ? x > r.low : x >= r.low) && x <= r.high;
  if (!ok) throw Error("config key '" + key + "' is " + v.dump() + ", outside its allowed range " + range_text(r));
}

void check(const json& cfg) {
  for (const Range& r : kRanges) {
    std::string key = r.key;
    if (key.size() > 2 && key.compare(key.size() - 2, 2, ".*") == 0) {
      key.resize(key.size() - 2);
      const json& list = at_path(cfg, key);
      for (size_t i = 0; i < list.size(); ++i) {
        if (!list[i].is_number_integer())
          throw Error("config key '" + key + "[" + std::to_string(i) + "]': expected a whole number, got " + list[i].dump());
        check_range(r, key + "[" + std::to_string(i) + "]", list[i]);
      }
    } else {
      check_range(r, key, at_path(cfg, key));
    }
  }
  for (const Choice& c : kChoices) {
    const json& v = at_path(cfg, c.key);
    if (std::any_of(c.values.begin(), c.values.end(), [&](const char* o) { return v == o; })) continue;
    std::string list;
    for (const char* o : c.values) list += std::string(list.empty() ? "" : ", ") + "\"" + o + "\"";
    throw Error("config key '" + std::string(c.key) + "' is " + v.dump() + ", not one of " + list);
  }
}

}  // namespace

json complete_run_config(const json& stored, const std::string& where) {
  json cfg = run_defaults();
  merge(cfg, stored, where);
  try {
    check(cfg);
  } catch (const Error& e) {
    throw Error(where + ": " + e.what());
  }
  return cfg;
}

std::string first_difference(const json& was, const json& now) {
  const json patch = json::diff(was, now);
  if (patch.empty()) return "no difference";
  const json::json_pointer ptr(patch[0]["path"].get<std::string>());
  std::string key = ptr.to_string().substr(1);
  std::replace(key.begin(), key.end(), '/', '.');
  const auto value = [&](const json& j) { return j.contains(ptr) ? j[ptr].dump() : std::string("absent"); };
  return "key '" + key + "' is " + value(was) + ", now " + value(now);
}

json parse_config(std::string_view text, const std::string& where) {
  try {
    return sdk::parse_config(text, where);
  } catch (const sdk::SyntaxError& e) {
    throw ConfigSyntaxError(e.what());
  } catch (const sdk::Error& e) {
    throw Error(e.what());
  }
}

std::string read_config_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw Error("cannot read config file " + path);
  std::stringstream ss;
  ss << f.rdbuf();
  std::string text = ss.str();
  // An empty file is a mistake (a failed write, the wrong file), not a request for the defaults.
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) throw Error("config file " + path + " is empty");
  return text;
}

json read_config_json(const std::string& path) { return parse_config(read_config_file(path), path); }

json resolve_run_config_over(const json& base, const std::string& file_json, const std::vector<std::string>& sets,
                             const std::string& file_name) {
  json cfg = complete_run_config(base, "base");
  const json id = cfg["env"]["id"];
  merge(cfg, parse_file(file_json, file_name), "config");
  for (const auto& s : sets) merge(cfg, parse_set(s), "--set");
  if (cfg["env"]["id"] != id) throw Error("a fine-tuning config cannot change the environment (env.id " + id.dump() + ")");
  check(cfg);
  return cfg;
}

json resolve_run_config(const std::string& env_id, const std::string& file_json, const std::vector<std::string>& sets,
                        const std::string& file_name) {
  json cfg = run_defaults();
  json file = parse_file(file_json, file_name);
  std::vector<json> set_objs;
  for (const auto& s : sets) set_objs.push_back(parse_set(s));
  // Which environment: --env, else the file's, else a set's, else the default.
  std::string id = env_id;
  if (id.empty()) id = env_id_in(file, "config");
  for (const auto& s : set_objs)
    if (std::string set_id = env_id_in(s, "--set"); !set_id.empty()) id = set_id;
  if (id.empty()) id = cfg["env"]["id"].get<std::string>();
  // The file's and the sets' environment config apply to the environment chosen, even when
  // they name another one (`--config fetch_pick_place.json --env env.fetch_ode` runs the
  // file's experiment on ODE): renaming it first keeps the merge from dropping that config.
  auto retarget = [&](json& j) {
    if (j.is_object() && j.contains("env") && j["env"].is_object() && j["env"].contains("id")) j["env"]["id"] = id;
  };
  retarget(file);
  for (auto& s : set_objs) retarget(s);
  merge(cfg, env_preset(id), "preset");
  merge(cfg, file, "config");
  for (size_t i = 0; i < sets.size(); ++i) merge(cfg, set_objs[i], "--set");
  cfg["env"]["id"] = id;
  check(cfg);
  return cfg;
}

}  // namespace hilorl
