// Automaton synthesis from a trained planner (the paper's Algorithm 3): run the planner and the
// options, and at each decision change record the truth values of the focused predicates of the
// new decision (a state) reached from the previous state by the previous decision (an edge);
// merge states so that the map stays deterministic; mark acceptance by the task's success
// metric; minimise with Hopcroft's algorithm; label states with their literals in words; export
// JSON / DOT (/ SVG with Graphviz); and replay the automaton itself as the controller.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hilorl/core/dfa.hpp"
#include "hilorl/core/hierarchy.hpp"

namespace hilorl {

// A conjunction of literals over input predicates (the focused predicates and their values) and,
// where the environment declares initiation sets, over the options that could not start: the
// decision was taken among the others.
struct Condition {
  std::vector<uint32_t> predicates;
  std::vector<uint8_t> values;
  std::vector<uint32_t> unavailable;  // options outside their initiation sets, ascending
  bool operator<(const Condition& o) const {
    if (predicates != o.predicates) return predicates < o.predicates;
    return values != o.values ? values < o.values : unavailable < o.unavailable;
  }
  bool operator==(const Condition& o) const {
    return predicates == o.predicates && values == o.values && unavailable == o.unavailable;
  }
};

struct AutomatonState {
  std::vector<std::pair<Condition, uint64_t>> conditions;  // disjunction, with visit counts
  uint64_t visits = 0;
  bool accepting = false;  // the task-accomplished state
};

struct Automaton {
  std::vector<std::string> options;
  std::vector<AutomatonState> states;
  uint32_t initial = 0;
  // transitions[state][option] = (target, count), target -1 = none.
  std::vector<std::vector<std::pair<int32_t, uint64_t>>> transitions;
  Dfa dfa() const;
  // The option taken most often out of `state` (-1 if none).
  // The state's most frequent outgoing option, among the available ones when `available` is given.
  int32_t best_option(uint32_t state, const uint32_t* available = nullptr) const;
};

struct FocusedSet {
  std::vector<uint32_t> predicates;
  std::string formula, readable;
};

struct SynthesisResult {
  Automaton unminimised, minimised;
  std::vector<FocusedSet> focused;  // per option
  uint32_t traces = 0, successes = 0;
};

// Run `traces` seeded episodes with deterministic decisions and build the automata.
SynthesisResult synthesise(Hierarchy& h, uint32_t traces, uint32_t volley, uint64_t seed);

struct ReplayResult {
  uint32_t episodes = 0;
  double agreement = 0;  // fraction of decisions where the automaton chose as the planner would
  double success = 0;    // mean of the success metric under the automaton's control
  std::map<std::string, double> metrics;
  nlohmann::json to_json() const;
};

// The minimised automaton as the controller: its state follows the predicates (a transition
// out of the current state is taken when its target's condition holds), and the state's most
// frequent option that may start acts.
ReplayResult replay(Hierarchy& h, const SynthesisResult& s, uint32_t episodes, uint32_t volley, uint64_t seed);

nlohmann::json automaton_json(const Hierarchy& h, const Automaton& a, const SynthesisResult& s);
std::string automaton_dot(const Hierarchy& h, const Automaton& a, const std::string& title);

// Write automaton{,_unminimised}.{json,dot} (and .svg when Graphviz's `dot` is installed) and
// replay.json into `dir`; returns the paths written.
std::vector<std::string> write_automaton_files(const Hierarchy& h, const SynthesisResult& s, const ReplayResult* replay,
                                               const std::string& dir);

struct AutomatonSummary {
  std::vector<std::string> files;
  uint32_t states = 0, unminimised_states = 0, traces = 0, successes = 0;
  double agreement = 0, replay_success = 0;
  nlohmann::json to_json() const;
};

// Synthesise from `traces` traces, replay over `replay_episodes`, write the files into `dir`;
// seeds and the volley come from the run config.
AutomatonSummary synthesise_and_write(Hierarchy& h, const nlohmann::json& run_config, uint32_t traces,
                                      uint32_t replay_episodes, const std::string& dir);

}  // namespace hilorl
