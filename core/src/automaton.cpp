#include "hilorl/core/automaton.hpp"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <numeric>

#include "hilorl/core/checkpoint.hpp"
#include "hilorl/core/error.hpp"
#include "hilorl/core/rng.hpp"
#include "hilorl/core/seed_streams.hpp"
#include "hilorl/core/volley.hpp"

namespace hilorl {

Dfa Automaton::dfa() const {
  Dfa d;
  d.states = static_cast<uint32_t>(states.size());
  d.symbols = static_cast<uint32_t>(options.size());
  d.initial = initial;
  for (const auto& s : states) d.accepting.push_back(s.accepting);
  d.delta.assign(size_t(d.states) * d.symbols, Dfa::kNone);
  for (uint32_t q = 0; q < d.states; ++q)
    for (uint32_t c = 0; c < d.symbols; ++c) d.delta[size_t(q) * d.symbols + c] = transitions[q][c].first;
  return d;
}

int32_t Automaton::best_option(uint32_t state, const uint32_t* available) const {
  int32_t best = -1;
  uint64_t most = 0;
  for (uint32_t c = 0; c < options.size(); ++c)
    if (transitions[state][c].first >= 0 && transitions[state][c].second > most && (!available || available[c]))
      most = transitions[state][c].second, best = c;
  return best;
}

namespace {

Condition condition_of(const FocusedSet& f, const double* preds, const uint32_t* available, uint32_t options) {
  Condition c;
  c.predicates = f.predicates;
  for (uint32_t i : f.predicates) c.values.push_back(preds[i] > 0.5);
  for (uint32_t o = 0; o < options; ++o)
    if (!available[o]) c.unavailable.push_back(o);
  return c;
}

void add_condition(AutomatonState& s, const Condition& c, uint64_t n) {
  for (auto& [cond, count] : s.conditions)
    if (cond == c) {
      count += n;
      return;
    }
  s.conditions.emplace_back(c, n);
}

// Algorithm 3's transition map with state merging: when a (state, option) pair already leads
// somewhere else, the two targets are the same automaton state and are merged (recursively, so
// the map stays deterministic).
class Builder {
 public:
  explicit Builder(uint32_t options) : k_(options) { accept_ = new_state(); }
  uint32_t state_for(const Condition& c) {
    auto it = index_.find(c);
    uint32_t s = it != index_.end() ? it->second : (index_[c] = new_state());
    s = find(s);
    add_condition(states_[s], c, 1);
    states_[s].visits++;
    return s;
  }
  uint32_t accept() { return find(accept_); }
  void edge(uint32_t from, uint32_t option, uint32_t to) {
    from = find(from);
    auto& t = trans_[from][option];
    t.second++;
    if (t.first < 0) t.first = static_cast<int32_t>(to);
    else merge(static_cast<uint32_t>(t.first), to);
  }
  void set_initial(uint32_t s) {
    if (initial_ < 0) initial_ = static_cast<int32_t>(s);
    else merge(static_cast<uint32_t>(initial_), s);
  }
  Automaton build(const std::vector<std::string>& names) {
    Automaton a;
    a.options = names;
    std::vector<int32_t> id(parent_.size(), -1);
    for (uint32_t s = 0; s < parent_.size(); ++s)
      if (find(s) == s && (states_[s].visits > 0 || s == find(accept_))) {
        id[s] = static_cast<int32_t>(a.states.size());
        AutomatonState st = states_[s];
        st.accepting = find(accept_) == s;
        a.states.push_back(st);
      }
    a.transitions.assign(a.states.size(), std::vector<std::pair<int32_t, uint64_t>>(k_, {-1, 0}));
    for (uint32_t s = 0; s < parent_.size(); ++s) {
      if (id[s] < 0) continue;
      for (uint32_t c = 0; c < k_; ++c) {
        auto [t, n] = trans_[s][c];
        if (t >= 0) a.transitions[id[s]][c] = {id[find(static_cast<uint32_t>(t))], n};
      }
    }
    a.initial = initial_ >= 0 ? static_cast<uint32_t>(id[find(static_cast<uint32_t>(initial_))]) : 0;
    return a;
  }

 private:
  uint32_t new_state() {
    parent_.push_back(static_cast<uint32_t>(parent_.size()));
    states_.emplace_back();
    trans_.emplace_back(k_, std::pair<int32_t, uint64_t>{-1, 0});
    return parent_.back();
  }
  uint32_t find(uint32_t s) {
    while (parent_[s] != s) s = parent_[s] = parent_[parent_[s]];
    return s;
  }
  void merge(uint32_t a, uint32_t b) {
    std::vector<std::pair<uint32_t, uint32_t>> work{{a, b}};
    while (!work.empty()) {
      auto [x, y] = work.back();
      work.pop_back();
      x = find(x), y = find(y);
      if (x == y) continue;
      if (y == find(accept_)) std::swap(x, y);  // keep the accept state as representative
      parent_[y] = x;
      for (auto& [c, n] : states_[y].conditions) add_condition(states_[x], c, n);
      states_[x].visits += states_[y].visits;
      for (uint32_t o = 0; o < k_; ++o) {
        auto& tx = trans_[x][o];
        const auto& ty = trans_[y][o];
        if (ty.first < 0) continue;
        if (tx.first < 0) tx.first = ty.first;
        else work.emplace_back(static_cast<uint32_t>(tx.first), static_cast<uint32_t>(ty.first));
        tx.second += ty.second;
      }
    }
  }
  uint32_t k_;
  uint32_t accept_;
  int32_t initial_ = -1;
  std::map<Condition, uint32_t> index_;
  std::vector<uint32_t> parent_;
  std::vector<AutomatonState> states_;
  std::vector<std::vector<std::pair<int32_t, uint64_t>>> trans_;
};

Automaton quotient(const Automaton& a, const Minimised& m) {
  Automaton q;
  q.options = a.options;
  q.states.resize(m.dfa.states);
  q.initial = m.dfa.initial;
  q.transitions.assign(m.dfa.states, std::vector<std::pair<int32_t, uint64_t>>(a.options.size(), {-1, 0}));
  for (uint32_t s = 0; s < a.states.size(); ++s) {
    int32_t t = m.state_of[s];
    if (t < 0) continue;
    for (const auto& [c, n] : a.states[s].conditions) add_condition(q.states[t], c, n);
    q.states[t].visits += a.states[s].visits;
    for (uint32_t o = 0; o < a.options.size(); ++o) q.transitions[t][o].second += a.transitions[s][o].second;
  }
  for (uint32_t t = 0; t < m.dfa.states; ++t) {
    q.states[t].accepting = m.dfa.accepting[t];
    for (uint32_t o = 0; o < a.options.size(); ++o) q.transitions[t][o].first = m.dfa.next(t, o);
    std::sort(q.states[t].conditions.begin(), q.states[t].conditions.end(),
              [](const auto& x, const auto& y) { return x.second > y.second; });
  }
  return q;
}

// Follow every trace as the controller follows the automaton (taking the planner's choices) and
// learn each state's decision list from the decisions taken while in it. A state no decision
// reached takes its most frequent edge, or the traces' most frequent option.
uint64_t learn_lists(Automaton& a, const std::vector<std::vector<DecisionSample>>& traces, uint32_t predicates,
                     const DecisionListParams& lp, uint64_t* agreed) {
  *agreed = 0;
  uint64_t undecided = 0;
  if (a.states.empty()) {  // no trace accepted: minimisation leaves nothing to follow
    for (const auto& trace : traces) undecided += trace.size();
    return undecided;
  }
  std::vector<std::vector<const DecisionSample*>> at(a.states.size());
  std::vector<uint64_t> chosen(a.options.size(), 0);
  AutomatonController c(a);
  for (const auto& trace : traces) {
    c.start();
    for (const DecisionSample& d : trace) {
      at[c.advance(d.preds.data(), d.available.data())].push_back(&d);
      c.take(d.choice);
      ++chosen[d.choice];
    }
  }
  const int32_t most = static_cast<int32_t>(std::max_element(chosen.begin(), chosen.end()) - chosen.begin());
  for (uint32_t q = 0; q < a.states.size(); ++q) {
    DecisionList& list = a.states[q].decisions;
    list = learn_decision_list(at[q], predicates, static_cast<uint32_t>(a.options.size()), lp);
    if (list.default_option < 0) list.default_option = a.best_option(q) >= 0 ? a.best_option(q) : most;
    undecided += count_decisions(list, at[q]);
    for (const Rule& r : list.rules) *agreed += r.agreed;
    *agreed += list.default_agreed;
  }
  return undecided;
}

}  // namespace

uint32_t AutomatonController::decide(const double* preds, const uint32_t* available, int32_t* rule) {
  const DecisionList& list = a_->states[advance(preds, available)].decisions;
  const int32_t r = list.decide(preds, available);
  if (rule) *rule = r;
  uint32_t o = 0;
  if (r != DecisionList::kNoRule) {
    o = list.option_of(r);
  } else {
    while (o + 1 < a_->options.size() && !available[o]) ++o;
  }
  take(o);
  return o;
}

SynthesisResult synthesise(Hierarchy& h, const SynthesisParams& p) {
  require_at_least(p.traces, 1, "automaton traces");
  SynthesisResult r;
  Worker& w = h.master();
  DecisionListParams lp = p.lists;
  for (uint32_t o = 0; o < h.option_count(); ++o) {
    PlannerExplanation e = w.planner->explain(o);
    FocusedSet f;
    f.predicates = e.indices;
    std::sort(f.predicates.begin(), f.predicates.end());
    f.predicates.erase(std::unique(f.predicates.begin(), f.predicates.end()), f.predicates.end());
    f.formula = e.formula;
    f.readable = h.readable(e.formula);
    lp.preferred.insert(lp.preferred.end(), f.predicates.begin(), f.predicates.end());
    r.focused.push_back(f);
  }
  Builder b(h.option_count());
  int64_t prev_state = -1, prev_option = -1;
  std::vector<std::vector<DecisionSample>> traces(p.traces);
  std::vector<DecisionSample>* trace = nullptr;
  VolleyHooks hooks;
  hooks.decide = [&](const double* preds, const uint32_t* available, uint32_t choice) {
    DecisionSample d;
    for (uint32_t i = 0; i < h.predicate_count(); ++i) d.preds.push_back(preds[i] > 0.5);
    for (uint32_t o = 0; o < h.option_count(); ++o) d.available.push_back(available[o] != 0);
    d.choice = choice;
    trace->push_back(std::move(d));
    if (choice != prev_option) {
      uint32_t s = b.state_for(condition_of(r.focused[choice], preds, available, h.option_count()));
      if (prev_state < 0) b.set_initial(s);
      else b.edge(static_cast<uint32_t>(prev_state), static_cast<uint32_t>(prev_option), s);
      prev_state = s;
      prev_option = choice;
    }
    return choice;
  };
  const VolleyParams& vp = p.volley;
  const int sm = h.success_metric();
  for (uint32_t i = 0; i < p.traces; ++i) {
    prev_state = prev_option = -1;
    trace = &traces[i];
    Episode ep = run_volley_episode(h, w, p.seed + i, VolleyMode::evaluate, vp, &hooks);
    bool success = sm >= 0 && ep.metrics[sm] > 0.5;
    if (success && prev_state >= 0) {
      b.edge(static_cast<uint32_t>(prev_state), static_cast<uint32_t>(prev_option), b.accept());
      ++r.successes;
    }
    r.decisions += traces[i].size();
  }
  r.traces = p.traces;
  r.unminimised = b.build(h.option_names());
  r.minimised = quotient(r.unminimised, hopcroft_minimise(r.unminimised.dfa()));
  uint64_t agreed = 0;
  learn_lists(r.unminimised, traces, h.predicate_count(), lp, &agreed);
  r.undecided = learn_lists(r.minimised, traces, h.predicate_count(), lp, &agreed);
  r.fit = r.decisions ? static_cast<double>(agreed) / r.decisions : 0.0;
  return r;
}

ReplayResult replay(Hierarchy& h, const Automaton& a, uint32_t episodes, const VolleyParams& vp, uint64_t seed) {
  if (a.options != h.option_names()) throw Error("replay: the automaton's options are not the run's");
  require_at_least(episodes, 1, "automaton replay episodes");
  ReplayResult r;
  r.episodes = episodes;
  r.planner = episodes_report(h, run_volley_episodes(h, seed, episodes, VolleyMode::evaluate, vp));
  if (a.states.empty()) return r;
  for (const auto& s : a.states) r.by_rule.emplace_back(s.decisions.rules.size() + 1, std::pair<uint64_t, uint64_t>{0, 0});
  AutomatonController c(a);
  VolleyHooks hooks;
  hooks.decide = [&](const double* preds, const uint32_t* available, uint32_t planner_choice) {
    int32_t rule = DecisionList::kNoRule;
    const uint32_t o = c.decide(preds, available, &rule);
    const bool same = o == planner_choice;
    ++r.decisions;
    r.agreed += same;
    if (rule == DecisionList::kNoRule) {
      ++r.undecided;
    } else {
      auto& n = r.by_rule[c.state()][rule];
      ++n.first;
      n.second += same;
    }
    return o;
  };
  std::vector<Episode> eps;
  for (uint32_t i = 0; i < episodes; ++i) {
    c.start();
    eps.push_back(run_volley_episode(h, h.master(), seed + i, VolleyMode::evaluate, vp, &hooks));
  }
  r.controller = episodes_report(h, eps);
  if (h.success_metric() >= 0) r.success = r.controller.metrics.at(h.metric_names()[h.success_metric()]).mean;
  r.agreement = r.decisions ? static_cast<double>(r.agreed) / r.decisions : 0.0;
  return r;
}

nlohmann::json ReplayResult::to_json() const {
  // Is the automaton's mean inside the planner's interval, per quantity?
  nlohmann::json within = nlohmann::json::object();
  within["return"] = planner.ret.contains(controller.ret.mean);
  within["length"] = planner.length.contains(controller.length.mean);
  nlohmann::json means = nlohmann::json::object();
  for (const auto& [k, v] : controller.metrics) {
    means[k] = v.mean;
    if (planner.metrics.count(k)) within[k] = planner.metrics.at(k).contains(v.mean);
  }
  nlohmann::json rules = nlohmann::json::array();
  for (const auto& state : by_rule) {
    nlohmann::json s = nlohmann::json::array();
    for (const auto& [n, k] : state) s.push_back({{"decisions", n}, {"agreed", k}});
    rules.push_back(s);
  }
  nlohmann::json a = controller.to_json(), p = planner.to_json();
  for (auto* j : {&a, &p}) j->erase("seconds"), j->erase("steps_per_second");
  return {{"episodes", episodes}, {"decisions", decisions},  {"agreed", agreed},     {"agreement", agreement},
          {"undecided", undecided}, {"success", success},     {"metrics", means},    {"automaton", a},
          {"planner", p},           {"within_planner_interval", within}, {"by_rule", rules}};
}

std::vector<std::string> write_automaton_files(const Hierarchy& h, const SynthesisResult& s, const ReplayResult* rp,
                                               const std::string& dir) {
  std::vector<std::string> written;
  const bool have_dot = std::system("command -v dot >/dev/null 2>&1") == 0;
  for (auto [name, a] : {std::pair<const char*, const Automaton*>{"automaton", &s.minimised},
                         std::pair<const char*, const Automaton*>{"automaton_unminimised", &s.unminimised}}) {
    std::string base = dir + "/" + name;
    nlohmann::json j = automaton_json(h, *a, s);
    j["minimised"] = a == &s.minimised;
    write_file_atomic(base + ".json", j.dump(2) + "\n");
    std::string title = std::string(a == &s.minimised ? "minimised" : "unminimised") + ": " +
                        std::to_string(a->states.size()) + (a->states.size() == 1 ? " state, " : " states, ") +
                        std::to_string(s.successes) + "/" + std::to_string(s.traces) + " traces accepted";
    write_file_atomic(base + ".dot", automaton_dot(j, title));
    written.push_back(base + ".json");
    written.push_back(base + ".dot");
    if (have_dot) {
      std::string cmd = "dot -Tsvg '" + base + ".dot' -o '" + base + ".svg.tmp' && mv '" + base + ".svg.tmp' '" + base + ".svg'";
      if (std::system(cmd.c_str()) == 0) written.push_back(base + ".svg");
    }
  }
  if (rp) {
    write_file_atomic(dir + "/replay.json", rp->to_json().dump(2) + "\n");
    written.push_back(dir + "/replay.json");
  }
  return written;
}

nlohmann::json AutomatonSummary::to_json() const {
  return {{"states", states},     {"unminimised_states", unminimised_states}, {"traces", traces},
          {"successes", successes}, {"rules", rules},                         {"agreement", replay.agreement},
          {"replay_success", replay.success}, {"replay", replay.to_json()},   {"files", files}};
}

uint64_t replay_seed(const nlohmann::json& cfg) { return Rng::derive(cfg["seed"], stream::kReplay); }

SynthesisParams synthesis_params(const nlohmann::json& cfg, uint32_t traces) {
  SynthesisParams p;
  p.traces = traces;
  p.volley = VolleyParams::from(cfg);
  p.seed = Rng::derive(cfg["seed"], stream::kSynthesis);
  p.lists.max_rules = cfg["automaton"]["max_rules"];
  p.lists.max_literals = cfg["automaton"]["max_literals"];
  return p;
}

AutomatonSummary synthesise_and_write(Hierarchy& h, const nlohmann::json& cfg, uint32_t traces, uint32_t replay_episodes,
                                      const std::string& dir) {
  SynthesisResult s = synthesise(h, synthesis_params(cfg, traces));
  AutomatonSummary sum;
  sum.replay = replay(h, s.minimised, replay_episodes, VolleyParams::from(cfg), replay_seed(cfg));
  sum.files = write_automaton_files(h, s, &sum.replay, dir);
  sum.states = static_cast<uint32_t>(s.minimised.states.size());
  sum.unminimised_states = static_cast<uint32_t>(s.unminimised.states.size());
  sum.traces = s.traces;
  sum.successes = s.successes;
  for (const auto& q : s.minimised.states) sum.rules += static_cast<uint32_t>(q.decisions.rules.size());
  return sum;
}

}  // namespace hilorl
