// planner.rules: first-match decisions, explain formulas checked by an independent evaluator,
// the errors that name the rule and position, and the sealed save blob.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "formula.hpp"
#include "load_plugin.hpp"

namespace {

const hilorl::ComponentRecord& comp() { return hilorl_test::component(RULES_PLUGIN, "planner.rules"); }
const hlr_planner_api* api() { return static_cast<const hlr_planner_api*>(comp().component->api); }

struct Planner : hilorl_test::PlannerHandle {
  explicit Planner(const std::string& cfg) : PlannerHandle(comp(), cfg) {}
  // The option with the largest logit for one input row.
  uint32_t choose(const std::vector<double>& x) const {
    std::vector<double> l(8);
    EXPECT_EQ(api_->forward(self_, 1, x.data(), 0, 0, l.data()), HLR_OK) << last_error();
    uint32_t best = 0;
    for (uint32_t o = 1; o < options; ++o)
      if (l[o] > l[best]) best = o;
    return best;
  }
  uint32_t options = 0;
};

// Overtaking over 4 inputs (0 blocked, 1 left free, 2 right free, 3 slow), 3 options.
const char* kOvertake = R"({"rules": [
  {"option": 1, "when": "p0 AND p1"},
  {"option": 2, "when": "p0 AND NOT p1 AND p2"},
  {"option": 1, "when": "(p3 OR FALSE) AND p1"}], "default": 0, "logit": 7})";

TEST(RulesPlanner, FirstMatchingRuleChoosesElseTheDefault) {
  Planner p(kOvertake);
  ASSERT_EQ(api()->bind(p.self(), 4, 3, 0), HLR_OK);
  p.options = 3;
  EXPECT_EQ(p.choose({1, 1, 1, 0}), 1u);  // rule 0 before rule 1
  EXPECT_EQ(p.choose({1, 0, 1, 0}), 2u);
  EXPECT_EQ(p.choose({0, 1, 0, 1}), 1u);  // rule 2
  EXPECT_EQ(p.choose({0, 0, 1, 1}), 0u);  // none: the default
  EXPECT_EQ(p.choose({0.4, 0.9, 0, 0}), 0u);  // truth is > 0.5
  // The chosen option gets `logit`, the others 0; train and evaluation forwards agree.
  std::vector<double> x = {1, 0, 1, 0, 0, 0, 0, 0}, l(6), lt(6);
  ASSERT_EQ(api()->forward(p.self(), 2, x.data(), 0, 0, l.data()), HLR_OK);
  ASSERT_EQ(api()->forward(p.self(), 2, x.data(), 1, 5, lt.data()), HLR_OK);
  EXPECT_EQ(l, (std::vector<double>{0, 0, 7, 7, 0, 0}));
  EXPECT_EQ(l, lt);
  EXPECT_EQ(api()->backward(p.self(), l.data()), HLR_OK);
  EXPECT_EQ(p.params().count, 0u);  // learns nothing
}

TEST(RulesPlanner, ExplainFormulaHoldsExactlyWhenTheOptionIsChosen) {
  Planner p(kOvertake);
  ASSERT_EQ(api()->bind(p.self(), 4, 3, 0), HLR_OK);
  p.options = 3;
  for (uint32_t o = 0; o < 3; ++o) {
    const auto [focus, text] = p.explain(o);
    hilorl_test::Formula f(text);
    for (uint32_t bits = 0; bits < 16; ++bits) {
      std::vector<double> x(4);
      for (int i = 0; i < 4; ++i) x[i] = (bits >> i) & 1;
      EXPECT_EQ(f.eval(x.data()), p.choose(x) == o) << "option " << o << " inputs " << bits << ": " << text;
    }
    // Every predicate a formula reads is in the focus set.
    for (uint32_t i = 0; i < 4; ++i) {
      if (text.find("p" + std::to_string(i)) != std::string::npos) {
        EXPECT_NE(std::find(focus.begin(), focus.end(), i), focus.end()) << "option " << o << " p" << i;
      }
    }
  }
  EXPECT_EQ(p.explain(2).first, (std::vector<uint32_t>{0, 1, 2}));  // rule 1 and rule 0's negation
  Planner none(R"({"rules": [{"option": 1, "when": "TRUE"}]})");
  ASSERT_EQ(api()->bind(none.self(), 2, 3, 0), HLR_OK);
  EXPECT_EQ(none.explain(2).second, "FALSE");  // never chosen
  uint32_t count = 0;
  uint64_t fsize = 0;
  EXPECT_EQ(api()->explain(none.self(), 3, nullptr, 0, &count, nullptr, 0, &fsize), HLR_ERR_INVALID_ARGUMENT);
}

TEST(RulesPlanner, ConfigErrorsNameTheRuleAndPosition) {
  const auto error_of = [](const std::string& cfg) {
    const hilorl_test::CreateFailure failed = hilorl_test::create_failure<hlr_planner_api>(comp(), cfg);
    EXPECT_NE(failed.status, HLR_OK) << cfg;
    return failed.message;
  };
  std::string e = error_of(R"({"rules": [{"option": 0, "when": "p0"}, {"option": 1, "when": "p1 AND (p2"}]})");
  EXPECT_NE(e.find("planner.rules.rules[1].when"), std::string::npos) << e;
  EXPECT_NE(e.find("expected ')' at position 10"), std::string::npos) << e;
  e = error_of(R"({"rules": [{"option": 0, "when": "p0 XOR p1"}]})");
  EXPECT_NE(e.find("unexpected text at position 3"), std::string::npos) << e;
  e = error_of(R"({"rules": [{"option": 0, "when": "AND p1"}]})");
  EXPECT_NE(e.find("expected p<i>"), std::string::npos) << e;
  // Deep nesting is an error, not a stack overflow; 200 levels are fine.
  e = error_of(R"({"rules": [{"option": 0, "when": ")" + std::string(100000, '(') + "p0" + std::string(100000, ')') + "\"}]}");
  EXPECT_NE(e.find("nested deeper than 200 levels"), std::string::npos) << e.substr(0, 200);
  e = error_of(R"({"rules": [{"option": 0, "when": ")" + [] {
    std::string f;
    for (int i = 0; i < 100000; ++i) f += "NOT ";
    return f + "p0";
  }() + "\"}]}");
  EXPECT_NE(e.find("nested deeper than 200 levels"), std::string::npos) << e.substr(0, 200);
  Planner deep(R"({"rules": [{"option": 1, "when": ")" + std::string(150, '(') + "NOT p0" + std::string(150, ')') + "\"}]}");
  ASSERT_EQ(api()->bind(deep.self(), 1, 2, 0), HLR_OK);
  deep.options = 2;
  EXPECT_EQ(deep.choose({0}), 1u);
  EXPECT_EQ(deep.choose({1}), 0u);
  e = error_of(R"({"rules": [{"option": 0, "if": "p0"}]})");
  EXPECT_NE(e.find("rules[0].if"), std::string::npos) << e;
  e = error_of(R"({"rules": [{"option": -1, "when": "p0"}]})");
  EXPECT_NE(e.find("rules[0].option"), std::string::npos) << e;
  e = error_of(R"({"rules": {"option": 0}})");
  EXPECT_NE(e.find("planner.rules.rules must be an array"), std::string::npos) << e;
  e = error_of(R"({"logit": 0})");
  EXPECT_NE(e.find("planner.rules.logit"), std::string::npos) << e;
  e = error_of(R"({"defualt": 1})");
  EXPECT_NE(e.find("defualt"), std::string::npos) << e;

  // Indices are checked at bind, against the real sizes.
  Planner wide(R"({"rules": [{"option": 0, "when": "p0 OR p7"}]})");
  EXPECT_EQ(api()->bind(wide.self(), 4, 2, 0), HLR_ERR_INVALID_ARGUMENT);
  EXPECT_NE(wide.last_error().find("rules[0].when reads p7, but there are 4 input predicates"), std::string::npos) << wide.last_error();
  Planner opt(R"({"rules": [{"option": 2, "when": "p0"}]})");
  EXPECT_EQ(api()->bind(opt.self(), 4, 2, 0), HLR_ERR_INVALID_ARGUMENT);
  EXPECT_NE(opt.last_error().find("rules[0].option = 2 is not an option index (2 options)"), std::string::npos) << opt.last_error();
  Planner def(R"({"default": 5})");
  EXPECT_EQ(api()->bind(def.self(), 4, 2, 0), HLR_ERR_INVALID_ARGUMENT);
  EXPECT_NE(def.last_error().find("planner.rules.default = 5"), std::string::npos) << def.last_error();
}

TEST(RulesPlanner, InputsMustBeTruthValues) {
  Planner p(kOvertake);
  std::vector<double> x = {0, 0, 0, 0}, l(3);
  EXPECT_EQ(api()->forward(p.self(), 1, x.data(), 0, 0, l.data()), HLR_ERR_STATE);  // before bind
  ASSERT_EQ(api()->bind(p.self(), 4, 3, 0), HLR_OK);
  x[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(api()->forward(p.self(), 1, x.data(), 0, 0, l.data()), HLR_ERR_NUMERIC);
  EXPECT_NE(p.last_error().find("preds[0][2]"), std::string::npos) << p.last_error();
  x[2] = 1.5;
  EXPECT_EQ(api()->forward(p.self(), 1, x.data(), 0, 0, l.data()), HLR_ERR_INVALID_ARGUMENT);
}

TEST(RulesPlanner, SaveLoadRoundTripsAndRejectsDamage) {
  Planner a(kOvertake), b(kOvertake);
  ASSERT_EQ(api()->bind(a.self(), 4, 3, 0), HLR_OK);
  hlr_planner_schedule st{};
  ASSERT_EQ(api()->schedule(a.self(), HLR_SCHEDULE_RESTART, 0, &st), HLR_OK);
  EXPECT_EQ(st.restarts, 1u);
  const std::vector<uint8_t> blob = a.save();
  ASSERT_EQ(api()->load(b.self(), blob.data(), blob.size()), HLR_OK) << b.last_error();  // load binds
  EXPECT_EQ(b.save(), blob);
  b.options = 3;
  EXPECT_EQ(b.choose({1, 0, 1, 0}), 2u);
  for (size_t i = 0; i < blob.size(); ++i) {
    std::vector<uint8_t> bad = blob;
    bad[i] ^= 0x10;
    EXPECT_EQ(api()->load(b.self(), bad.data(), bad.size()), HLR_ERR_CORRUPT) << "byte " << i;
  }
  for (size_t n = 0; n < blob.size(); ++n)
    EXPECT_EQ(api()->load(b.self(), blob.data(), n), HLR_ERR_CORRUPT) << "length " << n;
  Planner c(kOvertake);
  ASSERT_EQ(api()->bind(c.self(), 5, 3, 0), HLR_OK);
  EXPECT_EQ(api()->load(c.self(), blob.data(), blob.size()), HLR_ERR_INVALID_ARGUMENT);
  EXPECT_NE(c.last_error().find("saved for 4 inputs and 3 options, bound to 5 and 3"), std::string::npos) << c.last_error();
}

}  // namespace
