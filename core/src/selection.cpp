#include "hilorl/core/selection.hpp"

#include <algorithm>

#include "hilorl/core/error.hpp"
#include "hilorl/core/evaluation.hpp"

namespace hilorl {

std::optional<Candidate> Selection::end(uint32_t last) {
  std::optional<Candidate> kept;
  if (!kept_.state.empty() && kept_.epoch != last) kept = std::move(kept_);
  kept_ = {};
  start_.clear();
  return kept;
}

std::optional<Candidate> Selection::release() {
  std::optional<Candidate> kept;
  if (!kept_.state.empty()) kept = std::move(kept_);
  kept_ = {};
  return kept;
}

// The fields in the order format versions added them: 2 the kept candidate, 3 the start state of
// restarts, 4 the kept candidate's shortfall.
void Selection::write(sdk::Writer& w) const {
  w.put(kept_.score);
  w.put(kept_.epoch);
  w.put_vector(kept_.state);
  w.put_vector(start_);
  w.put(kept_.shortfall);
}

void Selection::read(sdk::Reader& r, uint32_t version) {
  if (version >= 2) {
    kept_.score = r.get<double>();
    kept_.epoch = r.get<uint32_t>();
    kept_.state = r.get_vector<uint8_t>();
  }
  if (version >= 3) start_ = r.get_vector<uint8_t>();
  if (version >= 4) kept_.shortfall = r.get<double>();
}

SelectParams SelectParams::from(const nlohmann::json& sel, const std::string& key, const std::string& env,
                                const std::vector<std::string>& names, int success_metric) {
  SelectParams p;
  p.episodes = sel["episodes"];
  p.every = sel["every"];
  p.restarts = sel["restarts"];
  p.by = sel["by"];
  if (success_metric >= 0) p.success_metric = names[success_metric];
  if (p.restarts > 1 && p.episodes == 0)
    throw Error("config key '" + key + ".restarts' is " + std::to_string(p.restarts) + ", but '" + key +
                ".episodes' is 0: the best run is chosen by validation");
  const bool named_success = std::find(names.begin(), names.end(), "success") != names.end();
  std::string known = "\"return\", \"length\"";
  if (success_metric >= 0 && !named_success) known += ", \"success\"";  // else listed as a metric
  for (const auto& n : names) known += ", \"" + n + "\"";
  const auto check_name = [&](const std::string& where, const std::string& name) {
    const bool ok = name == "return" || name == "length" || (name == "success" && success_metric >= 0) ||
                    std::find(names.begin(), names.end(), name) != names.end();
    if (!ok)
      throw Error("config key '" + where + "' names \"" + name + "\", which " + env + " does not measure (one of " + known +
                  ")");
  };
  check_name(key + ".by", p.by);
  for (const char* side : {"at_most", "at_least"})
    for (const auto& [name, bound] : sel[side].items()) {
      check_name(key + "." + side, name);
      if (!bound.is_number())
        throw Error("config key '" + key + "." + side + "." + name + "' must be a number, got " + bound.dump());
      (side == std::string("at_most") ? p.at_most : p.at_least).emplace_back(name, bound.get<double>());
    }
  return p;
}

double SelectParams::value(const EvalReport& v, const std::string& name) const {
  if (name == "return") return v.ret.mean;
  if (name == "length") return v.length.mean;
  return v.metrics.at(name == "success" && !success_metric.empty() ? success_metric : name).mean;
}

double SelectParams::shortfall(const EvalReport& v) const {
  double total = 0;
  for (const auto& [name, bound] : at_most) total += std::max(0.0, value(v, name) - bound);
  for (const auto& [name, bound] : at_least) total += std::max(0.0, bound - value(v, name));
  return total;
}

}  // namespace hilorl
