// Ordered decision lists: "option IF guard, ELSE IF ..., ELSE default", where a guard is a
// conjunction of literals over the input predicates P0 and the options' initiation sets.
// A rule applies when its guard holds and its option may start (an option never starts outside
// its initiation set; the planner, too, chooses among the options that may start). The first
// rule that applies decides; the default decides when none does.
//
// The learner is greedy sequential covering: each rule is grown literal by literal (FOIL's
// gain) until it covers only decisions of its option or reaches the literal cap; the rule that
// decides the most decisions right (minus the ones it decides wrong) is added, its decisions
// removed, until the rest agree on one option (the default) or the rule cap is reached.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace hilorl {

struct Literal {
  enum Kind : uint8_t { predicate = 0, available = 1 };
  Kind kind = predicate;
  uint32_t index = 0;  // predicate index in P0, or option index
  bool value = true;   // the predicate holds / the option may start
  bool operator==(const Literal& o) const { return kind == o.kind && index == o.index && value == o.value; }
  bool operator<(const Literal& o) const {
    if (kind != o.kind) return kind < o.kind;
    return index != o.index ? index < o.index : value < o.value;
  }
};

// Does the conjunction hold? `preds` are truth values (true above 0.5), `available` 1 / 0 per option.
template <class P, class A>
bool guard_holds(const std::vector<Literal>& guard, const P* preds, const A* available) {
  for (const Literal& l : guard) {
    const bool v = l.kind == Literal::predicate ? preds[l.index] > 0.5 : available[l.index] != 0;
    if (v != l.value) return false;
  }
  return true;
}

struct Rule {
  uint32_t option = 0;
  std::vector<Literal> guard;  // empty: TRUE
  // Synthesis decisions this rule decided, and how many of them the planner took the same way.
  uint64_t decisions = 0, agreed = 0;
};

struct DecisionList {
  std::vector<Rule> rules;
  int32_t default_option = -1;  // -1: none (an unfinished list)
  uint64_t default_decisions = 0, default_agreed = 0;
  static constexpr int32_t kNoRule = -1;
  // The rule that decides: its index, rules.size() for the default, kNoRule when nothing applies
  // (the default's option may not start, or there is no default).
  template <class P, class A>
  int32_t decide(const P* preds, const A* available) const {
    for (std::size_t i = 0; i < rules.size(); ++i)
      if (available[rules[i].option] && guard_holds(rules[i].guard, preds, available)) return static_cast<int32_t>(i);
    if (default_option >= 0 && available[default_option]) return static_cast<int32_t>(rules.size());
    return kNoRule;
  }
  uint32_t option_of(int32_t rule) const {
    return rule < static_cast<int32_t>(rules.size()) ? rules[rule].option : static_cast<uint32_t>(default_option);
  }
};

// One recorded decision: P0 and the initiation sets as bits, and the option the planner chose.
struct DecisionSample {
  std::vector<uint8_t> preds;
  std::vector<uint8_t> available;
  uint32_t choice = 0;
};

struct DecisionListParams {
  uint32_t max_rules = 12;    // rules before the default
  uint32_t max_literals = 4;  // literals per guard
  // Predicates tried first (the planner's focused predicates): a rule over them (and the
  // initiation sets) is kept unless a rule over all predicates decides more decisions right.
  std::vector<uint32_t> preferred;
};

// Learn a list that reproduces the samples' choices. The result is deterministic for the same
// samples in any order. No samples: no rules and no default.
DecisionList learn_decision_list(const std::vector<const DecisionSample*>& samples, uint32_t predicates,
                                 uint32_t options, const DecisionListParams& params);

// Fill the rules' and the default's decision counts from `samples`; returns how many samples no
// rule decided.
uint64_t count_decisions(DecisionList& list, const std::vector<const DecisionSample*>& samples);

}  // namespace hilorl
