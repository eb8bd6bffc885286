#include "hilorl/core/hierarchy.hpp"

#include <algorithm>
#include <regex>

#include "hilorl/core/rng.hpp"
#include "hilorl/core/seed_streams.hpp"

namespace hilorl {

void Worker::predicates(const double* obs, double* out) {
  for (auto& g : generators) {
    g->evaluate(1, obs, out);
    out += g->count();
  }
}

OptionPolicy option_policy(const nlohmann::json& cfg, const std::vector<std::string>& skills, uint32_t skill) {
  const nlohmann::json& opts = cfg["options"];
  std::string known;
  for (const auto& s : skills) known += (known.empty() ? "" : ", ") + s;
  for (const auto& [name, entry] : opts.items()) {
    const std::string key = "options." + name;
    if (std::find(skills.begin(), skills.end(), name) == skills.end())
      throw Error("config key '" + key + "': " + cfg["env"]["id"].get<std::string>() + " has no skill '" + name +
                  "' (" + known + ")");
    if (!entry.is_object()) throw Error("config key '" + key + "': expected an object {\"id\", \"config\"}, got " + entry.dump());
    for (const auto& [k, v] : entry.items()) {
      if (k != "id" && k != "config") throw Error("unknown config key '" + key + "." + k + "' (id, config)");
      if (k == "id" && !v.is_string()) throw Error("config key '" + key + ".id': expected a string, got " + v.dump());
      if (k == "config" && !v.is_object()) throw Error("config key '" + key + ".config': expected an object, got " + v.dump());
    }
  }
  OptionPolicy p{cfg["policy"]["id"], cfg["policy"]["config"]};
  const auto it = opts.find(skills.at(skill));
  if (it == opts.end()) return p;
  if (it->contains("id") && (*it)["id"] != p.id) p.id = (*it)["id"], p.config = nlohmann::json::object();
  if (it->contains("config")) p.config.update((*it)["config"], true);
  return p;
}

std::unique_ptr<Worker> Hierarchy::make_worker(const Registry& reg, const nlohmann::json& cfg, uint64_t seed,
                                               bool with_planner) {
  const hlr_host* host = reg.host();
  auto w = std::make_unique<Worker>();
  w->env = std::make_unique<Environment>(reg.get(cfg["env"]["id"], HLR_KIND_ENV), cfg["env"]["config"].dump(), host);
  const hlr_env_spec& spec = w->env->spec();
  const uint32_t skill_count = w->env->skill_count();
  if (!with_planner) return w;  // the flat baseline acts on the environment alone
  if (skill_count == 0)
    throw Error(w->env->id() + " has no skills: the hierarchy needs one option per skill (--flat trains without)");
  if (skill_count > stream::kMaxSkills)
    throw Error(w->env->id() + " has " + std::to_string(skill_count) + " skills; the hierarchy's seed streams are laid out for at most " +
                std::to_string(stream::kMaxSkills) + " (core/include/hilorl/core/seed_streams.hpp)");
  for (const auto& p : cfg["predicates"]) {
    // An entry without "config" takes the generator's defaults (operator[] on a missing key of a
    // const object is undefined).
    const nlohmann::json pc = p.contains("config") ? p["config"] : nlohmann::json::object();
    std::string pcfg;
    if (pc.is_string() && pc == "env-default") {
      const std::string* hint = w->env->predicate_hint(p["id"].get<std::string>());
      if (!hint)
        throw Error("predicates: " + w->env->id() + " has no default configuration for " + p["id"].get<std::string>() +
                    "; give 'config' explicitly");
      pcfg = *hint;
    } else {
      pcfg = pc.dump();
    }
    w->generators.push_back(std::make_unique<PredicateGenerator>(reg.get(p["id"], HLR_KIND_PREDICATES), pcfg, host, spec.observation));
  }
  uint32_t n_preds = 0;
  for (auto& g : w->generators) n_preds += g->count();
  if (n_preds == 0) throw Error("predicates: the generators produce no predicates");
  w->planner = std::make_unique<Planner>(reg.get(cfg["planner"]["id"], HLR_KIND_PLANNER), cfg["planner"]["config"].dump(),
                                         host, n_preds, skill_count, Rng::derive(seed, stream::kPlanner));
  const std::vector<std::string> skills = w->env->skill_names();
  for (uint32_t k = 0; k < skill_count; ++k) {
    const OptionPolicy op = option_policy(cfg, skills, k);
    w->options.push_back(std::make_unique<Policy>(reg.get(op.id, HLR_KIND_POLICY), op.config.dump(), host,
                                                  spec.observation, spec.action, Rng::derive(seed, stream::kOptions + k)));
  }
  return w;
}

Hierarchy::Hierarchy(const Registry& reg, const nlohmann::json& cfg, int workers, bool with_planner) {
  const uint64_t seed = cfg["seed"].get<uint64_t>();
  for (int i = 0; i < workers; ++i) workers_.push_back(make_worker(reg, cfg, seed, with_planner));
  Worker& m = master();
  const hlr_env_spec& spec = m.env->spec();
  obs_dim_ = spec.observation.dim;
  act_dim_ = spec.action.dim;
  if (with_planner) option_names_ = m.env->skill_names();
  metric_names_ = m.env->metric_names();
  success_metric_ = spec.success_metric < spec.metric_count ? static_cast<int>(spec.success_metric) : -1;
  for (auto& g : m.generators)
    for (uint32_t i = 0; i < g->count(); ++i) {
      hlr_predicate_info info = g->describe(i);
      pred_text_.push_back({info.id ? info.id : "", info.text ? info.text : ""});
    }
  n_preds_ = static_cast<uint32_t>(pred_text_.size());
  if (with_planner) {
    std::vector<int> sizes{static_cast<int>(n_preds_)};
    for (int h : cfg["ppo"]["critic_hidden"]) sizes.push_back(h);
    sizes.push_back(1);
    critic = nn::Mlp<double>(sizes, nn::Activation::relu, nn::Activation::identity);
    nn::Rng rng(Rng::derive(seed, stream::kCritic));
    critic.init(rng);
    const auto& ppo = cfg["ppo"];
    critic_opt = nn::Adam<double>(critic.size(), {ppo["critic_lr"].get<double>(), 0.9, 0.999, 1e-8, 0.0,
                                                  ppo["max_grad_norm"].get<double>()});
    hlr_planner_params p = m.planner->params();
    planner_opt = nn::Adam<double>(p.count, {ppo["lr"].get<double>(), 0.9, 0.999, 1e-8, ppo["weight_decay"].get<double>(),
                                             ppo["max_grad_norm"].get<double>()});
  }
  sync_replicas(true);
}

int Hierarchy::metric_index(const std::string& name) const {
  for (size_t i = 0; i < metric_names_.size(); ++i)
    if (metric_names_[i] == name) return static_cast<int>(i);
  return -1;
}

std::string Hierarchy::readable(const std::string& formula) const {
  std::string out;
  static const std::regex var("\\bp([0-9]+)\\b");
  auto begin = std::sregex_iterator(formula.begin(), formula.end(), var);
  size_t last = 0;
  for (auto it = begin; it != std::sregex_iterator(); ++it) {
    out += formula.substr(last, it->position() - last);
    size_t i = std::stoul((*it)[1].str());
    out += i < pred_text_.size() ? "[" + pred_text_[i].text + "]" : it->str();
    last = it->position() + it->length();
  }
  return out + formula.substr(last);
}

void Hierarchy::sync_replicas(bool options) {
  if (workers_.size() < 2) return;
  Worker& m = master();
  std::vector<uint8_t> planner_blob = m.planner ? m.planner->save() : std::vector<uint8_t>{};
  std::vector<std::vector<uint8_t>> option_blobs;
  if (options)
    for (auto& o : m.options) option_blobs.push_back(o->save(0));
  for (size_t i = 1; i < workers_.size(); ++i) {
    if (m.planner) workers_[i]->planner->load(planner_blob);
    if (options)
      for (size_t k = 0; k < option_blobs.size(); ++k) workers_[i]->options[k]->load(option_blobs[k]);
  }
}

}  // namespace hilorl
