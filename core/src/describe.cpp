#include "hilorl/core/describe.hpp"

#include <cmath>
#include <sstream>

#include "hilorl/core/components.hpp"
#include "hilorl/core/error.hpp"

namespace hilorl {
namespace {

using json = nlohmann::json;

const char* kind_of(const json& v) {
  if (v.is_boolean()) return "boolean";
  if (v.is_number_unsigned()) return "integer >= 0";
  if (v.is_number_integer()) return "integer";
  if (v.is_number()) return "number";
  if (v.is_string()) return "string";
  if (v.is_array()) return "list";
  if (v.is_object()) return "object";
  return "null";
}

// A bound as JSON: infinite bounds as the strings "-inf" / "inf" (JSON has no infinity).
json bound(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return v;
}

json box_json(const hlr_box& b, const std::vector<std::string>& docs) {
  json out = json::array();
  for (uint32_t i = 0; i < b.dim; ++i) {
    out.push_back({{"index", i}, {"name", b.names[i]}, {"low", bound(b.low[i])}, {"high", bound(b.high[i])}});
    if (i < docs.size() && !docs[i].empty()) out.back()["meaning"] = docs[i];
  }
  return out;
}

json env_json(Environment& env) {
  const hlr_env_spec& s = env.spec();
  const EnvCapabilities& caps = env.capabilities();
  json skills = json::array();
  for (uint32_t k = 0; k < env.skill_count(); ++k)
    skills.push_back({{"index", k}, {"name", caps.skill_names[k]}, {"description", caps.skill_descriptions[k]}});
  json metrics = json::array();
  for (uint32_t m = 0; m < s.metric_count; ++m) metrics.push_back({{"name", s.metric_names[m]}, {"success", m == s.success_metric}});
  json hints = json::array();
  for (const PredicateHint& h : env.predicate_hints()) hints.push_back({{"id", h.component}, {"config", json::parse(h.config_json)}});
  return {{"observation", box_json(s.observation, caps.observation_docs)},
          {"action", box_json(s.action, caps.action_docs)},
          {"max_episode_steps", s.max_episode_steps},
          {"metrics", metrics},
          {"skills", skills},
          {"initiation_sets", env.has_initiation()},
          {"can_save", env.can_save()},
          {"can_render", env.can_render()},
          {"default_predicates", hints}};
}

json predicates_json(const Registry& reg, const ComponentRecord& rec, const DescribeOptions& o) {
  Environment env(reg.get(o.env, HLR_KIND_ENV), o.env_config, reg.host());
  std::string config = o.config;
  if (config == "env-default") {
    const std::string* hint = env.predicate_hint(rec.component->id);
    if (!hint) throw Error(o.env + " has no default configuration for " + rec.component->id);
    config = *hint;
  }
  PredicateGenerator gen(rec, config, reg.host(), env.spec().observation);
  const hlr_box& obs = env.spec().observation;
  json out = json::array();
  for (uint32_t i = 0; i < gen.count(); ++i) {
    const hlr_predicate_info info = gen.describe(i);
    json sources = json::array();
    for (uint32_t j = 0; j < info.source_count; ++j) sources.push_back(obs.names[info.sources[j]]);
    out.push_back({{"index", i}, {"id", info.id ? info.id : ""}, {"text", info.text ? info.text : ""}, {"sources", sources}});
  }
  return out;
}

}  // namespace

json describe_component(const Registry& reg, const std::string& id, const DescribeOptions& o) {
  const ComponentRecord* rec = reg.find(id);
  if (!rec) throw Error("no component '" + id + "' is loaded (`hilorl plugins` lists them)");
  json d = component_listing(rec->library->entry(), *rec->component, rec->library->path());
  const hlr_plugin& entry = rec->library->entry();
  const char* docs_text = config_docs(entry, static_cast<uint32_t>(rec->component - entry.components));
  const json docs = docs_text ? json::parse(docs_text) : json::object();  // checked at load
  json keys = json::array();
  for (const auto& [key, value] : config_keys(json::parse(rec->component->default_config_json ? rec->component->default_config_json : "{}"))) {
    keys.push_back({{"key", key}, {"default", value}, {"type", kind_of(value)}});
    if (docs.contains(key)) keys.back()["meaning"] = docs[key];
  }
  d["config"] = keys;
  if (rec->component->kind == HLR_KIND_ENV) {
    Environment env(*rec, o.config, reg.host());
    d.update(env_json(env));
  } else if (rec->component->kind == HLR_KIND_PREDICATES && !o.env.empty()) {
    d["bound_to"] = o.env;
    d["predicates"] = predicates_json(reg, *rec, o);
  }
  return d;
}

std::string describe_text(const json& d) {
  std::ostringstream s;
  auto str = [](const json& v) { return v.is_string() ? v.get<std::string>() : v.dump(); };
  s << d["id"].get<std::string>() << " (" << str(d["kind"]) << "): " << str(d["description"]) << "\n"
    << "  plugin " << str(d["plugin"]) << " " << str(d["plugin_version"]) << " (ABI " << str(d["abi_version"]) << "), "
    << str(d["file"]) << "\n";
  s << "config keys (key = default (type): meaning):\n";
  for (const auto& k : d["config"]) {
    s << "  " << str(k["key"]) << " = " << k["default"].dump() << " (" << str(k["type"]) << ")";
    if (k.contains("meaning")) s << ": " << str(k["meaning"]);
    s << "\n";
  }
  auto space = [&](const char* title, const json& b) {
    s << title << " (" << b.size() << " features: index, name, [low, high], meaning):\n";
    for (const auto& f : b) {
      s << "  " << f["index"] << "  " << str(f["name"]) << "  [" << str(f["low"]) << ", " << str(f["high"]) << "]";
      if (f.contains("meaning")) s << "  " << str(f["meaning"]);
      s << "\n";
    }
  };
  if (d.contains("observation")) {
    space("observation", d["observation"]);
    space("action", d["action"]);
    s << "episode: at most " << d["max_episode_steps"] << " steps; metrics:";
    for (const auto& m : d["metrics"]) s << " " << str(m["name"]) << (m["success"].get<bool>() ? " (success)" : "");
    s << "\nskills (" << d["skills"].size() << "):\n";
    for (const auto& k : d["skills"]) s << "  " << k["index"] << "  " << str(k["name"]) << "  " << str(k["description"]) << "\n";
    s << "initiation sets: " << (d["initiation_sets"].get<bool>() ? "yes" : "no") << "; save/restore: "
      << (d["can_save"].get<bool>() ? "yes" : "no") << "; render: " << (d["can_render"].get<bool>() ? "yes" : "no") << "\n";
    s << "default predicates (\"config\": \"env-default\" of these generators):";
    if (d["default_predicates"].empty()) s << " none";
    for (const auto& h : d["default_predicates"]) s << " " << str(h["id"]);
    s << "\n";
    for (const auto& h : d["default_predicates"])
      s << "  `hilorl describe " << str(h["id"]) << " --env " << str(d["id"]) << " --config env-default` lists them\n";
  }
  if (d.contains("predicates")) {
    s << "predicates over " << str(d["bound_to"]) << " (" << d["predicates"].size() << "):\n";
    for (const auto& p : d["predicates"]) {
      s << "  " << p["index"] << "  " << str(p["text"]) << "  [reads";
      for (const auto& src : p["sources"]) s << " " << str(src);
      s << "]\n";
    }
  }
  return s.str();
}

}  // namespace hilorl
