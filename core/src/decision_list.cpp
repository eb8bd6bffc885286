#include "hilorl/core/decision_list.hpp"

#include <cmath>
#include <map>
#include <string>

namespace hilorl {

namespace {

// The distinct decisions with their multiplicities; features 0..P-1 are the predicates,
// P..P+K-1 "option k may start".
struct Table {
  uint32_t features = 0, predicates = 0;
  std::vector<std::vector<uint8_t>> bits;  // dense, per distinct decision
  std::vector<std::vector<uint32_t>> on;   // the features that are 1
  std::vector<uint32_t> choice;
  std::vector<double> weight;
};

Table tabulate(const std::vector<const DecisionSample*>& samples, uint32_t predicates, uint32_t options) {
  // Keyed by content, so the order of the samples does not matter.
  std::map<std::string, uint64_t> distinct;
  for (const DecisionSample* s : samples) {
    std::string key(s->preds.begin(), s->preds.end());
    key.append(s->available.begin(), s->available.end());
    for (int b = 0; b < 4; ++b) key.push_back(static_cast<char>(s->choice >> (8 * b)));
    ++distinct[key];
  }
  Table t;
  t.predicates = predicates;
  t.features = predicates + options;
  for (const auto& [key, n] : distinct) {
    std::vector<uint8_t> bits(t.features);
    for (uint32_t f = 0; f < t.features; ++f) bits[f] = key[f] != 0;
    uint32_t c = 0;
    for (int b = 0; b < 4; ++b) c |= static_cast<uint32_t>(static_cast<uint8_t>(key[t.features + b])) << (8 * b);
    std::vector<uint32_t> on;
    for (uint32_t f = 0; f < t.features; ++f)
      if (bits[f]) on.push_back(f);
    t.bits.push_back(std::move(bits));
    t.on.push_back(std::move(on));
    t.choice.push_back(c);
    t.weight.push_back(static_cast<double>(n));
  }
  return t;
}

Literal literal_of(const Table& t, uint32_t f, bool value) {
  return f < t.predicates ? Literal{Literal::predicate, f, value} : Literal{Literal::available, f - t.predicates, value};
}

struct Grown {
  Rule rule;
  double right = 0, wrong = 0;  // weight of the covered decisions of the rule's option / of others
  std::vector<uint32_t> cover;  // distinct decisions it decides
  bool preferred = false;
};

// Grow a rule for `option` over the rows in `rows` from the empty guard, one literal at a time.
Grown grow(const Table& t, const std::vector<uint32_t>& rows, uint32_t option, const std::vector<uint8_t>& allowed,
           uint32_t max_literals) {
  Grown g;
  g.rule.option = option;
  const uint32_t own = t.predicates + option;  // "option may start": implied by the rule
  for (uint32_t r : rows)
    if (t.bits[r][own]) {
      g.cover.push_back(r);
      (t.choice[r] == option ? g.right : g.wrong) += t.weight[r];
    }
  std::vector<uint8_t> used(t.features, 0);
  used[own] = 1;
  std::vector<double> right1(t.features), wrong1(t.features);
  while (g.wrong > 0 && g.rule.guard.size() < max_literals) {
    std::fill(right1.begin(), right1.end(), 0.0);
    std::fill(wrong1.begin(), wrong1.end(), 0.0);
    for (uint32_t r : g.cover) {
      auto& acc = t.choice[r] == option ? right1 : wrong1;
      for (uint32_t f : t.on[r]) acc[f] += t.weight[r];
    }
    const double base = std::log2(g.right / (g.right + g.wrong));
    double best_gain = 0, best_right = 0;
    int64_t best_f = -1;
    bool best_value = true;
    for (uint32_t f = 0; f < t.features; ++f) {
      if (used[f] || !allowed[f]) continue;
      for (bool value : {true, false}) {
        const double p = value ? right1[f] : g.right - right1[f], n = value ? wrong1[f] : g.wrong - wrong1[f];
        if (p <= 0 || n >= g.wrong) continue;
        const double gain = p * (std::log2(p / (p + n)) - base);
        // Ties: the literal that keeps more of the option's decisions, then the lower feature.
        if (gain > best_gain || (gain == best_gain && best_f >= 0 && p > best_right))
          best_gain = gain, best_right = p, best_f = f, best_value = value;
      }
    }
    if (best_f < 0) break;
    const uint32_t f = static_cast<uint32_t>(best_f);
    used[f] = 1;
    g.rule.guard.push_back(literal_of(t, f, best_value));
    std::vector<uint32_t> kept;
    g.right = g.wrong = 0;
    for (uint32_t r : g.cover)
      if ((t.bits[r][f] != 0) == best_value) {
        kept.push_back(r);
        (t.choice[r] == option ? g.right : g.wrong) += t.weight[r];
      }
    g.cover.swap(kept);
  }
  return g;
}

// Is a better than b? More decided right (net of wrong), then a preferred-predicate rule, then
// the shorter guard, then the lower option.
bool better(const Grown& a, const Grown& b) {
  const double sa = a.right - a.wrong, sb = b.right - b.wrong;
  if (sa != sb) return sa > sb;
  if (a.preferred != b.preferred) return a.preferred;
  if (a.rule.guard.size() != b.rule.guard.size()) return a.rule.guard.size() < b.rule.guard.size();
  return a.rule.option < b.rule.option;
}

}  // namespace

DecisionList learn_decision_list(const std::vector<const DecisionSample*>& samples, uint32_t predicates, uint32_t options,
                                 const DecisionListParams& params) {
  DecisionList list;
  if (samples.empty()) return list;
  const Table t = tabulate(samples, predicates, options);
  std::vector<uint8_t> all(t.features, 1), preferred(t.features, 0);
  for (uint32_t p : params.preferred)
    if (p < predicates) preferred[p] = 1;
  for (uint32_t k = 0; k < options; ++k) preferred[predicates + k] = 1;
  std::vector<uint32_t> rows(t.bits.size());
  for (uint32_t r = 0; r < rows.size(); ++r) rows[r] = r;
  while (!rows.empty()) {
    std::vector<double> count(options, 0.0);
    double total = 0;
    for (uint32_t r : rows) count[t.choice[r]] += t.weight[r], total += t.weight[r];
    uint32_t majority = 0;
    for (uint32_t k = 1; k < options; ++k)
      if (count[k] > count[majority]) majority = k;
    list.default_option = static_cast<int32_t>(majority);
    if (count[majority] == total || list.rules.size() >= params.max_rules) break;
    Grown best;
    bool found = false;
    for (uint32_t k = 0; k < options; ++k) {
      if (count[k] == 0) continue;
      for (bool pref : {true, false}) {
        Grown g = grow(t, rows, k, pref ? preferred : all, params.max_literals);
        g.preferred = pref;
        if (!found || better(g, best)) best = std::move(g), found = true;
      }
    }
    // A rule must decide more right than wrong, or the rest is left to the default.
    if (!found || best.right <= best.wrong) break;
    list.rules.push_back(best.rule);
    std::vector<uint8_t> covered(t.bits.size(), 0);
    for (uint32_t r : best.cover) covered[r] = 1;
    std::vector<uint32_t> rest;
    for (uint32_t r : rows)
      if (!covered[r]) rest.push_back(r);
    rows.swap(rest);
    if (rows.empty()) list.default_option = static_cast<int32_t>(best.rule.option);
  }
  return list;
}

uint64_t count_decisions(DecisionList& list, const std::vector<const DecisionSample*>& samples) {
  for (auto& r : list.rules) r.decisions = r.agreed = 0;
  list.default_decisions = list.default_agreed = 0;
  uint64_t undecided = 0;
  for (const DecisionSample* s : samples) {
    const int32_t r = list.decide(s->preds.data(), s->available.data());
    if (r == DecisionList::kNoRule) {
      ++undecided;
      continue;
    }
    const bool same = list.option_of(r) == s->choice;
    if (r < static_cast<int32_t>(list.rules.size())) list.rules[r].decisions++, list.rules[r].agreed += same;
    else list.default_decisions++, list.default_agreed += same;
  }
  return undecided;
}

}  // namespace hilorl
