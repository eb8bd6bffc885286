// Automaton synthesis from a trained planner (the paper's Algorithm 3): run the planner and the
// options, and at each decision change record the truth values of the focused predicates of the
// new decision (a state) reached from the previous state by the previous decision (an edge);
// merge states so that the map stays deterministic; mark acceptance by the task's success
// metric; minimise with Hopcroft's algorithm; label states with their literals in words; export
// JSON / DOT (/ SVG with Graphviz); and replay the automaton itself as the controller.
//
// Beyond Algorithm 3: the option an automaton state takes is not its most frequent edge but an
// ordered decision list (decision_list.hpp) learned from every decision the planner took while
// the automaton, followed as the controller follows it, was in that state. The planner's
// decision depends on the initiation sets and on all options' circuits, not only on the focused
// predicates of the option it took, so the edges alone do not say which option is taken when.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hilorl/core/decision_list.hpp"
#include "hilorl/core/dfa.hpp"
#include "hilorl/core/hierarchy.hpp"
#include "hilorl/core/volley.hpp"
#include "hilorl/core/evaluation.hpp"

namespace hilorl {

// A conjunction of literals over input predicates (the focused predicates and their values) and,
// where the environment declares initiation sets, over the options that could not start: the
// decision was taken among the others. Synthesis writes exact valuations; an edited file may say
// less, or that an option must be able to start.
struct Condition {
  std::vector<uint32_t> predicates;
  std::vector<uint8_t> values;
  std::vector<uint32_t> unavailable;  // options outside their initiation sets, ascending
  std::vector<uint32_t> available;    // options that must be able to start (only in edited files)
  bool operator<(const Condition& o) const {
    if (predicates != o.predicates) return predicates < o.predicates;
    if (values != o.values) return values < o.values;
    return unavailable != o.unavailable ? unavailable < o.unavailable : available < o.available;
  }
  bool operator==(const Condition& o) const {
    return predicates == o.predicates && values == o.values && unavailable == o.unavailable && available == o.available;
  }
  template <class P, class A>
  bool holds(const P* preds, const A* avail) const {
    for (size_t i = 0; i < predicates.size(); ++i)
      if ((preds[predicates[i]] > 0.5) != (values[i] != 0)) return false;
    for (uint32_t o : unavailable)
      if (avail[o]) return false;
    for (uint32_t o : available)
      if (!avail[o]) return false;
    return true;
  }
};

struct AutomatonState {
  std::vector<std::pair<Condition, uint64_t>> conditions;  // disjunction, with visit counts
  uint64_t visits = 0;
  bool accepting = false;  // the task-accomplished state
  DecisionList decisions;  // which option the state takes
  // Does one of the conditions hold? (The controller enters the state when it does.)
  template <class P, class A>
  bool holds(const P* preds, const A* avail) const {
    for (const auto& [c, n] : conditions)
      if (c.holds(preds, avail)) return true;
    return false;
  }
};

struct Automaton {
  std::vector<std::string> options;
  std::vector<AutomatonState> states;
  uint32_t initial = 0;
  // transitions[state][option] = (target, count), target -1 = none.
  std::vector<std::vector<std::pair<int32_t, uint64_t>>> transitions;
  Dfa dfa() const;
  // The state's most frequent outgoing option (-1 if none), among the available ones when
  // `available` is given (a state no decision reached takes it as its default).
  int32_t best_option(uint32_t state, const uint32_t* available = nullptr) const;
};

struct FocusedSet {
  std::vector<uint32_t> predicates;
  std::string formula, readable;
};

// The automaton as the controller. At an episode's first decision it is in the initial state;
// at every later one it follows the transition of the option it took last when the target's
// condition holds (else it stays); then its state's decision list chooses. When no rule applies
// (the default's option may not start) it takes the first option that may start.
class AutomatonController {
 public:
  explicit AutomatonController(const Automaton& a) : a_(&a) {}
  void start() { state_ = -1, option_ = -1; }
  // Move to this decision's state (as decide does) without choosing; then take(option).
  template <class P, class A>
  uint32_t advance(const P* preds, const A* available) {
    if (state_ < 0) {
      state_ = a_->initial;
    } else if (option_ >= 0) {
      const int32_t t = a_->transitions[state_][option_].first;
      if (t >= 0 && a_->states[t].holds(preds, available)) state_ = t;
    }
    return static_cast<uint32_t>(state_);
  }
  void take(uint32_t option) { option_ = option; }
  // The option to take; `rule` gets the deciding rule (DecisionList::decide; kNoRule: fallback).
  uint32_t decide(const double* preds, const uint32_t* available, int32_t* rule = nullptr);
  uint32_t state() const { return static_cast<uint32_t>(state_); }

 private:
  const Automaton* a_;
  int32_t state_ = -1, option_ = -1;
};

struct SynthesisParams {
  uint32_t traces = 2000;
  VolleyParams volley{};  // the run's volleys (length, termination), as in evaluation
  uint64_t seed = 0;
  DecisionListParams lists;  // `preferred` is filled with the focused predicates
};

struct SynthesisResult {
  Automaton unminimised, minimised;
  std::vector<FocusedSet> focused;  // per option
  uint32_t traces = 0, successes = 0;
  uint64_t decisions = 0;   // every decision of the traces (the decision lists' samples)
  uint64_t undecided = 0;   // of those, the ones no rule of the minimised automaton decides
  double fit = 0;           // the minimised lists' agreement with the planner on the traces
};

// Run `traces` seeded episodes with deterministic decisions and build the automata.
SynthesisResult synthesise(Hierarchy& h, const SynthesisParams& p);

struct ReplayResult {
  uint32_t episodes = 0;
  uint64_t decisions = 0, agreed = 0;
  uint64_t undecided = 0;  // decisions no rule decided (the controller's fallback)
  double agreement = 0;    // fraction of decisions where the automaton chose as the planner would
  double success = 0;      // mean of the success metric under the automaton's control
  EvalReport controller;   // the task metrics under the automaton's control
  EvalReport planner;      // the planner's on the same episodes
  // Per state: decisions each rule decided (the default last) and how many as the planner.
  std::vector<std::vector<std::pair<uint64_t, uint64_t>>> by_rule;
  nlohmann::json to_json() const;
};

// The automaton as the controller on `episodes` seeded episodes, asking the planner at every
// decision what it would have taken, and the planner itself on the same episodes.
ReplayResult replay(Hierarchy& h, const Automaton& a, uint32_t episodes, const VolleyParams& volley, uint64_t seed);

// ---- the automaton file (automaton_file.cpp)

nlohmann::json automaton_json(const Hierarchy& h, const Automaton& a, const SynthesisResult& s);
// DOT from the JSON form (its texts): boxes with the states' conditions and decision lists,
// wrapped; transitions labelled by their options.
std::string automaton_dot(const nlohmann::json& automaton, const std::string& title);
// An automaton file, checked against the run's predicates and options; errors name the file,
// the state and the rule or transition.
Automaton load_automaton(const Hierarchy& h, const nlohmann::json& j, const std::string& where);
Automaton load_automaton_file(const Hierarchy& h, const std::string& path);
// A guard or condition in words / as a formula over p<i>, e.g. "NOT merge_left may start".
std::string guard_text(const Hierarchy& h, const std::vector<Literal>& guard);
std::string guard_formula(const Hierarchy& h, const std::vector<Literal>& guard);

// Write automaton{,_unminimised}.{json,dot} (and .svg when Graphviz's `dot` is installed) and
// replay.json into `dir`; returns the paths written.
std::vector<std::string> write_automaton_files(const Hierarchy& h, const SynthesisResult& s, const ReplayResult* replay,
                                               const std::string& dir);

struct AutomatonSummary {
  std::vector<std::string> files;
  uint32_t states = 0, unminimised_states = 0, traces = 0, successes = 0, rules = 0;
  ReplayResult replay;
  nlohmann::json to_json() const;
};

// The replay's episodes: seeded apart from training, validation, evaluation and the traces.
uint64_t replay_seed(const nlohmann::json& run_config);
SynthesisParams synthesis_params(const nlohmann::json& run_config, uint32_t traces);

// Synthesise from `traces` traces, replay over `replay_episodes`, write the files into `dir`;
// seeds, the volley and the lists' caps come from the run config.
AutomatonSummary synthesise_and_write(Hierarchy& h, const nlohmann::json& run_config, uint32_t traces,
                                      uint32_t replay_episodes, const std::string& dir);

}  // namespace hilorl
