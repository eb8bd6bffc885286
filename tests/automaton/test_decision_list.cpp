// The decision-list learner on decisions with a known answer: a masked argmax over a priority
// that depends on the predicates (what the evaluated planner computes), caps, ties and order;
// and the lists' figure.
#include <gtest/gtest.h>

#include <algorithm>

#include "hilorl/core/automaton.hpp"
#include "hilorl/core/decision_list.hpp"
#include "hilorl/core/rng.hpp"

using namespace hilorl;

namespace {

// 3 options, 6 predicates. The preference is o2 > o0 > o1 when p0 holds, else o0 > o1 > o2 with
// o1 first when p1 and p2 both hold; the choice is the most preferred option that may start.
uint32_t masked_argmax(const std::vector<uint8_t>& p, const std::vector<uint8_t>& avail) {
  std::vector<uint32_t> order = p[0] ? std::vector<uint32_t>{2, 0, 1}
                                     : p[1] && p[2] ? std::vector<uint32_t>{1, 0, 2} : std::vector<uint32_t>{0, 1, 2};
  for (uint32_t o : order)
    if (avail[o]) return o;
  return 0;
}

std::vector<DecisionSample> samples(uint64_t seed, uint32_t n) {
  Rng rng(seed);
  std::vector<DecisionSample> out;
  for (uint32_t i = 0; i < n; ++i) {
    DecisionSample s;
    for (int k = 0; k < 6; ++k) s.preds.push_back(rng.uniform() < 0.5);
    do {
      s.available.clear();
      for (int k = 0; k < 3; ++k) s.available.push_back(rng.uniform() < 0.7);
    } while (std::count(s.available.begin(), s.available.end(), 1) == 0);
    s.choice = masked_argmax(s.preds, s.available);
    out.push_back(s);
  }
  return out;
}

std::vector<const DecisionSample*> pointers(const std::vector<DecisionSample>& v) {
  std::vector<const DecisionSample*> p;
  for (const auto& s : v) p.push_back(&s);
  return p;
}

bool same(const DecisionList& a, const DecisionList& b) {
  if (a.default_option != b.default_option || a.rules.size() != b.rules.size()) return false;
  for (size_t i = 0; i < a.rules.size(); ++i)
    if (a.rules[i].option != b.rules[i].option || !(a.rules[i].guard == b.rules[i].guard)) return false;
  return true;
}

}  // namespace

TEST(DecisionList, ReproducesAMaskedArgmaxAndGeneralises) {
  const auto train = samples(1, 2000), test = samples(2, 2000);
  DecisionList d = learn_decision_list(pointers(train), 6, 3, {});
  EXPECT_EQ(count_decisions(d, pointers(train)), 0u);
  uint64_t agreed = d.default_agreed, decided = d.default_decisions;
  for (const Rule& r : d.rules) agreed += r.agreed, decided += r.decisions;
  EXPECT_EQ(decided, train.size());
  EXPECT_EQ(agreed, train.size());
  // On new decisions too: the list is the function, not a table of the samples.
  for (const auto& s : test) {
    const int32_t r = d.decide(s.preds.data(), s.available.data());
    ASSERT_NE(r, DecisionList::kNoRule);
    EXPECT_EQ(d.option_of(r), s.choice);
  }
  // Short: the function needs a handful of rules over p0, p1, p2 and the initiation sets only.
  EXPECT_LE(d.rules.size(), 6u);
  for (const Rule& r : d.rules)
    for (const Literal& l : r.guard) {
      if (l.kind == Literal::predicate) {
        EXPECT_LE(l.index, 2u);
      }
      EXPECT_FALSE(l.kind == Literal::available && l.index == r.option) << "a rule's own option is implied";
    }
}

TEST(DecisionList, APureSetIsItsDefaultAndNoSamplesNoDefault) {
  auto s = samples(3, 200);
  for (auto& x : s) x.choice = 1, x.available[1] = 1;
  DecisionList d = learn_decision_list(pointers(s), 6, 3, {});
  EXPECT_TRUE(d.rules.empty());
  EXPECT_EQ(d.default_option, 1);
  EXPECT_EQ(learn_decision_list({}, 6, 3, {}).default_option, -1);
}

TEST(DecisionList, CapsBoundTheRulesAndTheGuards) {
  const auto s = samples(4, 2000);
  DecisionListParams p;
  p.max_rules = 1;
  p.max_literals = 1;
  DecisionList d = learn_decision_list(pointers(s), 6, 3, p);
  EXPECT_LE(d.rules.size(), 1u);
  for (const Rule& r : d.rules) EXPECT_LE(r.guard.size(), 1u);
  EXPECT_GE(d.default_option, 0);
}

TEST(DecisionList, TheSameSamplesInAnyOrderGiveTheSameList) {
  auto s = samples(5, 1500);
  DecisionList a = learn_decision_list(pointers(s), 6, 3, {});
  std::reverse(s.begin(), s.end());
  std::rotate(s.begin(), s.begin() + 400, s.end());
  EXPECT_TRUE(same(a, learn_decision_list(pointers(s), 6, 3, {})));
}

// Predicate 5 is a copy of predicate 0: the list uses whichever is preferred (the focused one).
TEST(DecisionList, PreferredPredicatesWinTies) {
  auto s = samples(6, 2000);
  for (auto& x : s) x.preds[5] = x.preds[0];
  DecisionListParams p;
  p.preferred = {5, 1, 2};
  DecisionList d = learn_decision_list(pointers(s), 6, 3, p);
  bool uses5 = false;
  for (const Rule& r : d.rules)
    for (const Literal& l : r.guard) {
      EXPECT_FALSE(l.kind == Literal::predicate && l.index == 0);
      uses5 = uses5 || (l.kind == Literal::predicate && l.index == 5);
    }
  EXPECT_TRUE(uses5);
  EXPECT_EQ(count_decisions(d, pointers(s)), 0u);
}

// A rule applies only when its option may start; when no rule applies and the default's option
// may not start either, nothing decides.
TEST(DecisionList, ARuleAppliesOnlyWhenItsOptionMayStart) {
  DecisionList d;
  d.rules.push_back({2, {{Literal::predicate, 0, true}}});
  d.default_option = 0;
  const std::vector<uint8_t> p{1};
  EXPECT_EQ(d.decide(p.data(), std::vector<uint8_t>{1, 1, 1}.data()), 0);
  EXPECT_EQ(d.decide(p.data(), std::vector<uint8_t>{1, 1, 0}.data()), 1);  // the default
  EXPECT_EQ(d.decide(p.data(), std::vector<uint8_t>{0, 1, 0}.data()), DecisionList::kNoRule);
}

// The figure: labels wrapped to a fixed width however long the guard, a one-state automaton
// drawn as its decision list (its conditions say nothing: it is never left), parallel edges as one.
TEST(AutomatonDot, LabelsWrapAndOneStateIsItsDecisionList) {
  std::string longest;
  for (int i = 0; i < 30; ++i) longest += "NOT predicate_" + std::to_string(i) + " in [0, 1) AND ";
  longest += "merge_left may start";
  const nlohmann::json one = {
      {"initial", 0},
      {"states", {{{"id", 0}, {"initial", true}, {"conditions", {{{"text", "a condition never shown"}}}},
                   {"decision_list", {{"rules", {{{"option", "merge_left"}, {"text", longest}}}}, {"default", {{"option", "accelerate"}}}}}}}},
      {"transitions", {{{"from", 0}, {"option", "accelerate"}, {"to", 0}, {"count", 5}},
                       {{"from", 0}, {"option", "merge_left"}, {"to", 0}, {"count", 2}}}}};
  const std::string dot = automaton_dot(one, "t");
  const size_t start = dot.find("q0 [label=\""), end = dot.find("\"", start + 11);
  ASSERT_NE(start, std::string::npos);
  const std::string label = dot.substr(start + 11, end - start - 11);
  size_t lines = 0;
  for (size_t p = 0, q; (q = label.find("\\l", p)) != std::string::npos; p = q + 2, ++lines)
    EXPECT_LE(q - p, 48u) << label.substr(p, q - p);
  EXPECT_GT(lines, 10u);  // the long guard, over many short lines
  EXPECT_EQ(dot.find("a condition never shown"), std::string::npos);
  EXPECT_NE(dot.find("ELSE accelerate"), std::string::npos);
  EXPECT_NE(dot.find("shape=box"), std::string::npos);
  EXPECT_NE(dot.find("q0 -> q0 [label=\"accelerate (5)\\nmerge_left (2)\"]"), std::string::npos) << dot;
}
