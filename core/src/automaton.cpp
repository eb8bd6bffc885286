#include "hilorl/core/automaton.hpp"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <numeric>

#include "hilorl/core/checkpoint.hpp"
#include "hilorl/core/rng.hpp"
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

// The condition in the predicates' words, e.g. "l0 - l1 in [0.1, inf) AND NOT merge_left may start".
std::string condition_text(const Hierarchy& h, const Condition& c) {
  std::vector<std::string> literals;
  for (size_t i = 0; i < c.predicates.size(); ++i)
    literals.push_back((c.values[i] ? "" : "NOT ") + h.predicate_texts()[c.predicates[i]].text);
  for (uint32_t o : c.unavailable) literals.push_back("NOT " + h.option_names()[o] + " may start");
  if (literals.empty()) return "TRUE";
  std::string s = literals[0];
  for (size_t i = 1; i < literals.size(); ++i) s += " AND " + literals[i];
  return s;
}

std::string dot_escape(const std::string& s) {
  std::string o;
  for (char ch : s) {
    if (ch == '"' || ch == '\\') o += '\\';
    o += ch;
  }
  return o;
}

}  // namespace

SynthesisResult synthesise(Hierarchy& h, uint32_t traces, uint32_t volley, uint64_t seed) {
  SynthesisResult r;
  Worker& w = h.master();
  for (uint32_t o = 0; o < h.option_count(); ++o) {
    PlannerExplanation e = w.planner->explain(o);
    FocusedSet f;
    f.predicates = e.indices;
    std::sort(f.predicates.begin(), f.predicates.end());
    f.predicates.erase(std::unique(f.predicates.begin(), f.predicates.end()), f.predicates.end());
    f.formula = e.formula;
    f.readable = h.readable(e.formula);
    r.focused.push_back(f);
  }
  Builder b(h.option_count());
  int64_t prev_state = -1, prev_option = -1;
  VolleyHooks hooks;
  hooks.decide = [&](const double* preds, const uint32_t* available, uint32_t choice) {
    if (choice != prev_option) {
      uint32_t s = b.state_for(condition_of(r.focused[choice], preds, available, h.option_count()));
      if (prev_state < 0) b.set_initial(s);
      else b.edge(static_cast<uint32_t>(prev_state), static_cast<uint32_t>(prev_option), s);
      prev_state = s;
      prev_option = choice;
    }
    return choice;
  };
  VolleyParams vp;
  vp.volley = volley;
  const int sm = h.success_metric();
  for (uint32_t i = 0; i < traces; ++i) {
    prev_state = prev_option = -1;
    Episode ep = run_volley_episode(h, w, seed + i, VolleyMode::evaluate, vp, &hooks);
    bool success = sm >= 0 && ep.metrics[sm] > 0.5;
    if (success && prev_state >= 0) {
      b.edge(static_cast<uint32_t>(prev_state), static_cast<uint32_t>(prev_option), b.accept());
      ++r.successes;
    }
  }
  r.traces = traces;
  r.unminimised = b.build(h.option_names());
  r.minimised = quotient(r.unminimised, hopcroft_minimise(r.unminimised.dfa()));
  return r;
}

ReplayResult replay(Hierarchy& h, const SynthesisResult& s, uint32_t episodes, uint32_t volley, uint64_t seed) {
  const Automaton& a = s.minimised;
  ReplayResult r;
  r.episodes = episodes;
  if (a.states.empty()) return r;
  Worker& w = h.master();
  // Does state q's condition hold for these predicates and these available options?
  auto holds = [&](uint32_t q, const double* preds, const uint32_t* available) {
    for (const auto& [c, n] : a.states[q].conditions) {
      bool ok = true;
      for (size_t i = 0; i < c.predicates.size() && ok; ++i) ok = (preds[c.predicates[i]] > 0.5) == (c.values[i] != 0);
      for (size_t i = 0; i < c.unavailable.size() && ok; ++i) ok = !available[c.unavailable[i]];
      if (ok) return true;
    }
    return false;
  };
  int64_t state = -1, option = -1;
  uint64_t decisions = 0, agree = 0;
  VolleyHooks hooks;
  hooks.decide = [&](const double* preds, const uint32_t* available, uint32_t planner_choice) {
    if (state < 0) {
      state = a.initial;
    } else if (option >= 0) {
      int32_t t = a.transitions[state][option].first;
      // The accept state's own condition is empty (never holds) unless decision states merged into it.
      if (t >= 0 && holds(static_cast<uint32_t>(t), preds, available)) state = t;
    }
    int32_t o = a.best_option(static_cast<uint32_t>(state), available);
    if (o < 0) o = option >= 0 && available[option] ? static_cast<int32_t>(option) : static_cast<int32_t>(planner_choice);
    option = o;
    ++decisions;
    agree += static_cast<uint32_t>(o) == planner_choice;
    return static_cast<uint32_t>(o);
  };
  VolleyParams vp;
  vp.volley = volley;
  std::vector<double> msum(h.metric_names().size(), 0.0);
  for (uint32_t i = 0; i < episodes; ++i) {
    state = option = -1;
    Episode ep = run_volley_episode(h, w, seed + i, VolleyMode::evaluate, vp, &hooks);
    for (size_t m = 0; m < msum.size(); ++m) msum[m] += ep.metrics[m];
  }
  for (size_t m = 0; m < msum.size(); ++m) r.metrics[h.metric_names()[m]] = episodes ? msum[m] / episodes : 0.0;
  if (h.success_metric() >= 0) r.success = r.metrics[h.metric_names()[h.success_metric()]];
  r.agreement = decisions ? static_cast<double>(agree) / decisions : 0.0;
  return r;
}

nlohmann::json ReplayResult::to_json() const {
  return {{"episodes", episodes}, {"agreement", agreement}, {"success", success}, {"metrics", metrics}};
}

nlohmann::json automaton_json(const Hierarchy& h, const Automaton& a, const SynthesisResult& s) {
  nlohmann::json states = nlohmann::json::array(), trans = nlohmann::json::array(), acc = nlohmann::json::array();
  for (uint32_t q = 0; q < a.states.size(); ++q) {
    nlohmann::json conds = nlohmann::json::array();
    for (const auto& [c, n] : a.states[q].conditions) {
      nlohmann::json lits = nlohmann::json::array();
      for (size_t i = 0; i < c.predicates.size(); ++i) {
        uint32_t p = c.predicates[i];
        lits.push_back({{"predicate", p}, {"id", h.predicate_texts()[p].id}, {"text", h.predicate_texts()[p].text},
                        {"value", c.values[i] != 0}});
      }
      for (uint32_t o : c.unavailable) lits.push_back({{"option", h.option_names()[o]}, {"available", false}});
      conds.push_back({{"literals", lits}, {"text", condition_text(h, c)}, {"visits", n}});
    }
    states.push_back({{"id", q}, {"initial", q == a.initial}, {"accepting", a.states[q].accepting},
                      {"visits", a.states[q].visits}, {"conditions", conds}});
    if (a.states[q].accepting) acc.push_back(q);
    for (uint32_t o = 0; o < a.options.size(); ++o)
      if (a.transitions[q][o].first >= 0)
        trans.push_back({{"from", q}, {"option", a.options[o]}, {"to", a.transitions[q][o].first},
                         {"count", a.transitions[q][o].second}});
  }
  nlohmann::json focused = nlohmann::json::object();
  for (uint32_t o = 0; o < a.options.size(); ++o)
    focused[a.options[o]] = {{"predicates", s.focused[o].predicates}, {"formula", s.focused[o].formula},
                             {"text", s.focused[o].readable}};
  return {{"options", a.options}, {"initial", a.initial},   {"accepting", acc},         {"states", states},
          {"transitions", trans}, {"focused", focused},     {"traces", s.traces},       {"successes", s.successes}};
}

std::string automaton_dot(const Hierarchy& h, const Automaton& a, const std::string& title) {
  std::string d = "digraph automaton {\n  rankdir=LR;\n  label=\"" + dot_escape(title) +
                  "\";\n  labelloc=t;\n  node [fontname=\"Helvetica\", fontsize=10];\n  edge [fontname=\"Helvetica\", fontsize=10];\n"
                  "  start [shape=point, label=\"\"];\n";
  for (uint32_t q = 0; q < a.states.size(); ++q) {
    std::string label = "q" + std::to_string(q);
    if (a.states[q].accepting) label += "\\ntask accomplished";
    size_t shown = 0;
    for (const auto& [c, n] : a.states[q].conditions) {
      if (shown++ == 3) {
        label += "\\n(+" + std::to_string(a.states[q].conditions.size() - 3) + " more)";
        break;
      }
      label += "\\n" + dot_escape(condition_text(h, c));
    }
    d += "  q" + std::to_string(q) + " [shape=" + (a.states[q].accepting ? "doublecircle" : "circle") + ", label=\"" + label +
         "\"];\n";
  }
  d += "  start -> q" + std::to_string(a.initial) + ";\n";
  for (uint32_t q = 0; q < a.states.size(); ++q)
    for (uint32_t o = 0; o < a.options.size(); ++o)
      if (a.transitions[q][o].first >= 0)
        d += "  q" + std::to_string(q) + " -> q" + std::to_string(a.transitions[q][o].first) + " [label=\"" +
             dot_escape(a.options[o]) + " (" + std::to_string(a.transitions[q][o].second) + ")\"];\n";
  return d + "}\n";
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
                        std::to_string(a->states.size()) + " states, " + std::to_string(s.successes) + "/" +
                        std::to_string(s.traces) + " traces accepted";
    write_file_atomic(base + ".dot", automaton_dot(h, *a, title));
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
  return {{"states", states},       {"unminimised_states", unminimised_states}, {"traces", traces},
          {"successes", successes}, {"agreement", agreement},                   {"replay_success", replay_success},
          {"files", files}};
}

AutomatonSummary synthesise_and_write(Hierarchy& h, const nlohmann::json& cfg, uint32_t traces, uint32_t replay_episodes,
                                      const std::string& dir) {
  const uint32_t volley = cfg["volley"];
  const uint64_t seed = cfg["seed"];
  SynthesisResult s = synthesise(h, traces, volley, Rng::derive(seed, 5000));
  ReplayResult r = replay(h, s, replay_episodes, volley, Rng::derive(seed, 6000));
  AutomatonSummary sum;
  sum.files = write_automaton_files(h, s, &r, dir);
  sum.states = static_cast<uint32_t>(s.minimised.states.size());
  sum.unminimised_states = static_cast<uint32_t>(s.unminimised.states.size());
  sum.traces = s.traces;
  sum.successes = s.successes;
  sum.agreement = r.agreement;
  sum.replay_success = r.success;
  return sum;
}

}  // namespace hilorl
