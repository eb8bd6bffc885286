// planner.rules: a hand-written planner, the human-specified high level the paper contrasts
// HiLoRL with. An ordered list of rules "option <- formula over the input predicates"; the first
// rule whose formula holds chooses, otherwise the default option. It learns nothing (no
// parameters): run it with planner_training.epochs = 0 to measure what a given set of options can
// do under a known decision rule, or to replay a formula read off a trained planner.
//
// Config (every key with its default):
//   rules []        [{"option": i, "when": "FORMULA"}, ...], tried in order. FORMULA uses the
//                   syntax explain() prints: p<i> (input predicate i, true when > 0.5), TRUE,
//                   FALSE, NOT, AND, OR, parentheses (precedence NOT > AND > OR).
//   default 0       the option chosen when no rule holds.
//   logit 20        the chosen option's logit (the others get 0): 20 makes the training
//                   softmax deterministic too (e^-20).
// Formulas are parsed at creation (syntax errors name the rule and the position); predicate and
// option indices are checked at bind, when the sizes are known.
#include <cctype>
#include <cmath>
#include <cstring>
#include <set>
#include <string>
#include <vector>

#include "hilorl/cpp/plugin.hpp"

namespace {

using hilorl::sdk::Error;
using hilorl::sdk::json;

constexpr const char* kId = "planner.rules";
constexpr const char* kDefaults = R"({"rules": [], "default": 0, "logit": 20.0})";
constexpr uint32_t kMagic = 0x4C555248;  // "HRUL"
constexpr uint32_t kVersion = 1;

// A formula compiled to nodes; children come before their parent.
struct Formula {
  enum Op : uint8_t { kVar, kConst, kNot, kAnd, kOr };
  struct Node {
    Op op;
    uint32_t a = 0, b = 0;  // children (kNot: a; kAnd / kOr: a, b); kVar: a = input; kConst: a = value
  };
  std::vector<Node> nodes;
  uint32_t root = 0;
  std::string text;

  bool eval(const double* x) const { return eval(x, root); }
  bool eval(const double* x, uint32_t n) const {
    const Node& q = nodes[n];
    switch (q.op) {
      case kVar: return x[q.a] > 0.5;
      case kConst: return q.a != 0;
      case kNot: return !eval(x, q.a);
      case kAnd: return eval(x, q.a) && eval(x, q.b);
      case kOr: return eval(x, q.a) || eval(x, q.b);
    }
    return false;
  }
  void inputs(std::set<uint32_t>& out) const {
    for (const Node& q : nodes)
      if (q.op == kVar) out.insert(q.a);
  }
};

// Recursive descent over the explain() syntax.
class Parser {
 public:
  Parser(const std::string& text, std::string where) : s_(text), where_(std::move(where)) {}
  Formula parse() {
    f_.text = s_;
    f_.root = parse_or();
    skip();
    if (pos_ != s_.size()) fail("unexpected text");
    return f_;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    const std::string quoted = s_.size() <= 120 ? s_ : s_.substr(0, 120) + "...";
    throw Error(HLR_ERR_INVALID_ARGUMENT, where_ + ": " + what + " at position " + std::to_string(pos_) + " in \"" + quoted + "\"");
  }
  void skip() {
    while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_]))) ++pos_;
  }
  bool word(const char* w) {
    skip();
    const size_t n = std::strlen(w);
    if (s_.compare(pos_, n, w) != 0) return false;
    if (pos_ + n < s_.size() && std::isalnum(static_cast<unsigned char>(s_[pos_ + n]))) return false;
    pos_ += n;
    return true;
  }
  uint32_t add(Formula::Op op, uint32_t a = 0, uint32_t b = 0) {
    f_.nodes.push_back({op, a, b});
    return static_cast<uint32_t>(f_.nodes.size() - 1);
  }
  uint32_t parse_or() {
    uint32_t v = parse_and();
    while (word("OR")) v = add(Formula::kOr, v, parse_and());
    return v;
  }
  uint32_t parse_and() {
    uint32_t v = parse_not();
    while (word("AND")) v = add(Formula::kAnd, v, parse_not());
    return v;
  }
  uint32_t parse_not() {
    // Nesting (NOT chains, parentheses) recurses here, in parse_atom and in eval: bound it.
    if (++depth_ > kMaxDepth) fail("nested deeper than " + std::to_string(kMaxDepth) + " levels");
    const uint32_t v = word("NOT") ? add(Formula::kNot, parse_not()) : parse_atom();
    --depth_;
    return v;
  }
  uint32_t parse_atom() {
    skip();
    if (pos_ < s_.size() && s_[pos_] == '(') {
      ++pos_;
      const uint32_t v = parse_or();
      skip();
      if (pos_ >= s_.size() || s_[pos_] != ')') fail("expected ')'");
      ++pos_;
      return v;
    }
    if (word("TRUE")) return add(Formula::kConst, 1);
    if (word("FALSE")) return add(Formula::kConst, 0);
    if (pos_ < s_.size() && s_[pos_] == 'p') {
      size_t end = pos_ + 1;
      while (end < s_.size() && std::isdigit(static_cast<unsigned char>(s_[end]))) ++end;
      if (end == pos_ + 1 || end - pos_ > 10) fail("expected a predicate index after 'p'");
      const uint64_t i = std::stoull(s_.substr(pos_ + 1, end - pos_ - 1));
      if (i > 0xFFFFFFFFull) fail("predicate index too large");
      pos_ = end;
      return add(Formula::kVar, static_cast<uint32_t>(i));
    }
    fail(pos_ < s_.size() ? "expected p<i>, TRUE, FALSE, NOT or '('" : "unexpected end");
  }
  const std::string& s_;
  std::string where_;
  static constexpr int kMaxDepth = 200;
  size_t pos_ = 0;
  int depth_ = 0;
  Formula f_;
};

class RulesPlanner final : public hilorl::sdk::Planner {
 public:
  RulesPlanner(const hilorl::sdk::Config& cfg, hilorl::sdk::Host) {
    const json& rules = cfg.at("rules");
    if (!rules.is_array()) throw Error(HLR_ERR_INVALID_ARGUMENT, std::string(kId) + ".rules must be an array");
    for (size_t i = 0; i < rules.size(); ++i) {
      const json& r = rules[i];
      const std::string where = std::string(kId) + ".rules[" + std::to_string(i) + "]";
      if (!r.is_object()) throw Error(HLR_ERR_INVALID_ARGUMENT, where + " must be an object {\"option\": i, \"when\": \"FORMULA\"}");
      for (auto it = r.begin(); it != r.end(); ++it)
        if (it.key() != "option" && it.key() != "when")
          throw Error(HLR_ERR_INVALID_ARGUMENT, "unknown config key '" + where + "." + it.key() + "' (option, when)");
      if (!r.contains("option") || !r["option"].is_number_unsigned())
        throw Error(HLR_ERR_INVALID_ARGUMENT, where + ".option must be an option index >= 0");
      if (!r.contains("when") || !r["when"].is_string())
        throw Error(HLR_ERR_INVALID_ARGUMENT, where + ".when must be a formula string");
      rules_.push_back({r["option"].get<uint32_t>(), Parser(r["when"].get<std::string>(), where + ".when").parse()});
    }
    default_ = cfg.get<uint32_t>("default");
    logit_ = cfg.get<double>("logit");
    if (!(logit_ > 0 && std::isfinite(logit_)))
      throw Error(HLR_ERR_INVALID_ARGUMENT, std::string(kId) + ".logit must be a finite number > 0");
  }

  void bind(uint32_t inputs, uint32_t options, uint64_t) override {
    const auto check = [&](uint32_t option, const std::string& where) {
      if (option >= options)
        throw Error(HLR_ERR_INVALID_ARGUMENT, where + " = " + std::to_string(option) + " is not an option index (" +
                                                  std::to_string(options) + " options)");
    };
    check(default_, std::string(kId) + ".default");
    for (size_t i = 0; i < rules_.size(); ++i) {
      const std::string where = std::string(kId) + ".rules[" + std::to_string(i) + "]";
      check(rules_[i].option, where + ".option");
      std::set<uint32_t> used;
      rules_[i].when.inputs(used);
      if (!used.empty() && *used.rbegin() >= inputs)
        throw Error(HLR_ERR_INVALID_ARGUMENT, where + ".when reads p" + std::to_string(*used.rbegin()) + ", but there are " +
                                                  std::to_string(inputs) + " input predicates (p0 .. p" +
                                                  std::to_string(inputs - 1) + ")");
    }
    inputs_ = inputs, options_ = options;
  }

  // No parameters: PPO has nothing to update.
  hlr_planner_params params() override { return hlr_planner_params{sizeof(hlr_planner_params), 0, nullptr, nullptr}; }

  uint32_t decide(const double* x) const {
    for (const Rule& r : rules_)
      if (r.when.eval(x)) return r.option;
    return default_;
  }

  void forward(uint32_t batch, const double* preds, bool, uint64_t, double* logits) override {
    bound_check("forward");
    hilorl::sdk::check_truth_values(preds, batch, inputs_);
    for (uint32_t b = 0; b < batch; ++b) {
      double* l = logits + static_cast<size_t>(b) * options_;
      std::fill(l, l + options_, 0.0);
      l[decide(preds + static_cast<size_t>(b) * inputs_)] = logit_;
    }
  }

  void backward(const double*) override { bound_check("backward"); }  // nothing to differentiate

  hlr_planner_schedule schedule(uint32_t event, bool) override { return hilorl::sdk::count_restarts(event, restarts_); }

  // First match wins, so option o is chosen when a rule for o holds and no earlier rule does.
  hilorl::sdk::Explanation explain(uint32_t option) const override {
    bound_check("explain");
    hilorl::sdk::check_option(option, options_);
    std::set<uint32_t> focus;
    std::string formula, none_before;  // none_before: NOT (earlier rules) as a conjunction
    const auto disjoin = [&](const std::string& term) { formula += (formula.empty() ? "" : " OR ") + term; };
    std::set<uint32_t> read_so_far;  // a rule's condition includes every earlier rule's negation
    for (const Rule& r : rules_) {
      const std::string cond = "(" + r.when.text + ")";
      r.when.inputs(read_so_far);
      if (r.option == option) {
        disjoin(none_before.empty() ? cond : "(" + none_before + " AND " + cond + ")");
        focus.insert(read_so_far.begin(), read_so_far.end());
      }
      none_before += (none_before.empty() ? "NOT " : " AND NOT ") + cond;
    }
    if (option == default_) {
      disjoin(none_before.empty() ? "TRUE" : "(" + none_before + ")");
      focus.insert(read_so_far.begin(), read_so_far.end());
    }
    if (formula.empty()) formula = "FALSE";
    return {std::vector<uint32_t>(focus.begin(), focus.end()), formula};
  }

  // The state is the configuration: the blob records the shape it was bound to.
  std::vector<uint8_t> save() const override {
    bound_check("save");
    hilorl::sdk::Writer w;
    w.put(kMagic), w.put(kVersion), w.put(inputs_), w.put(options_), w.put(restarts_);
    w.seal();
    return w.bytes;
  }

  void load(const uint8_t* data, uint64_t size) override {
    auto r = hilorl::sdk::Reader::sealed(data, size, std::string(kId) + " state");
    r.expect_magic(kMagic, kVersion);
    const uint32_t inputs = r.get<uint32_t>(), options = r.get<uint32_t>(), restarts = r.get<uint32_t>();
    r.expect_end();
    if (inputs == 0 || options == 0) r.fail("zero inputs or options");
    if (inputs_ && (inputs != inputs_ || options != options_))
      throw Error(HLR_ERR_INVALID_ARGUMENT, std::string(kId) + " state: saved for " + std::to_string(inputs) + " inputs and " +
                                                std::to_string(options) + " options, bound to " + std::to_string(inputs_) +
                                                " and " + std::to_string(options_));
    if (!inputs_) bind(inputs, options, 0);
    restarts_ = restarts;
  }

 private:
  struct Rule {
    uint32_t option;
    Formula when;
  };
  void bound_check(const char* what) const {
    if (!inputs_) throw Error(HLR_ERR_STATE, std::string(what) + " called before bind");
  }
  std::vector<Rule> rules_;
  uint32_t default_ = 0, inputs_ = 0, options_ = 0, restarts_ = 0;
  double logit_ = 20;
};

const char* const kDocs = R"json({
    "rules": "[{\"option\": i, \"when\": \"FORMULA\"}, ...] over the inputs p<i>, tried in order",
    "default": "the option chosen when no rule holds",
    "logit": "the chosen option's logit (the others get 0); 20 makes the softmax deterministic too"
})json";

const hilorl::sdk::Component kComponents[] = {hilorl::sdk::planner_component<RulesPlanner>(
    kId, "Hand-written planner: ordered rules 'option <- formula over the input predicates' (learns nothing).", kDefaults,
    kDocs)};

}  // namespace

HLR_SDK_PLUGIN("hilorl-planner-rules", "0.1.0", kComponents)
