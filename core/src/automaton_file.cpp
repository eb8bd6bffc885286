// The automaton file: the JSON a synthesis writes and the controller reads back (the same
// format, so that a person can edit it), and its DOT figure.
#include <algorithm>
#include <cstdint>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "hilorl/core/automaton.hpp"
#include "hilorl/core/error.hpp"

namespace hilorl {

using nlohmann::json;

namespace {

std::vector<Literal> condition_literals(const Condition& c) {
  std::vector<Literal> g;
  for (size_t i = 0; i < c.predicates.size(); ++i) g.push_back({Literal::predicate, c.predicates[i], c.values[i] != 0});
  for (uint32_t o : c.unavailable) g.push_back({Literal::available, o, false});
  for (uint32_t o : c.available) g.push_back({Literal::available, o, true});
  return g;
}

std::string join(const std::vector<std::string>& parts, const std::string& sep) {
  std::string s;
  for (size_t i = 0; i < parts.size(); ++i) s += (i ? sep : "") + parts[i];
  return s;
}

json literal_json(const Hierarchy& h, const Literal& l) {
  if (l.kind == Literal::available) return {{"option", h.option_names()[l.index]}, {"available", l.value}};
  const auto& p = h.predicate_texts()[l.index];
  return {{"predicate", l.index}, {"id", p.id}, {"text", p.text}, {"value", l.value}};
}

json literals_json(const Hierarchy& h, const std::vector<Literal>& g) {
  json a = json::array();
  for (const Literal& l : g) a.push_back(literal_json(h, l));
  return a;
}

// A rule's guard in words; an empty one reads as what it implies, "<option> may start".
std::string rule_text(const Hierarchy& h, const Rule& r) {
  return r.guard.empty() ? h.option_names()[r.option] + " may start" : guard_text(h, r.guard);
}

std::string list_text(const Hierarchy& h, const DecisionList& d) {
  std::string s;
  for (size_t i = 0; i < d.rules.size(); ++i)
    s += (i ? "ELSE IF " : "IF ") + rule_text(h, d.rules[i]) + " THEN " + h.option_names()[d.rules[i].option] + "\n";
  const std::string def = d.default_option >= 0 ? h.option_names()[d.default_option] : "?";
  return s + (d.rules.empty() ? def : "ELSE " + def);
}

// ---- reading

[[noreturn]] void fail(const std::string& where, const std::string& what) { throw Error(where + ": " + what); }

const json& member(const json& o, const char* key, const std::string& where) {
  auto it = o.find(key);
  if (it == o.end()) fail(where, std::string("'") + key + "' is missing");
  return *it;
}

bool boolean(const json& o, const char* key, const std::string& where) {
  const json& v = member(o, key, where);
  if (!v.is_boolean()) fail(where, std::string("'") + key + "' must be true or false, got " + v.dump());
  return v.get<bool>();
}

bool is_count(const json& v) { return v.is_number_integer() && v.get<int64_t>() >= 0; }

uint32_t unsigned_of(const json& v, const std::string& where, const std::string& what) {
  if (!is_count(v) || v.get<int64_t>() > UINT32_MAX) fail(where, what + " must be a non-negative integer, got " + v.dump());
  return v.get<uint32_t>();
}

class Reader {
 public:
  Reader(const Hierarchy& h, std::string file) : h_(h), file_(std::move(file)) {
    for (uint32_t i = 0; i < h.predicate_count(); ++i) {
      auto [it, fresh] = ids_.emplace(h.predicate_texts()[i].id, i);
      if (!fresh) it->second = -1;  // ambiguous: the index must say which
    }
  }
  std::string at(const std::string& where) const { return file_ + ": " + where; }

  uint32_t option(const json& v, const std::string& where) const {
    if (!v.is_string()) fail(at(where), "an option must be a name, got " + v.dump());
    const auto& names = h_.option_names();
    auto it = std::find(names.begin(), names.end(), v.get<std::string>());
    if (it == names.end()) fail(at(where), "unknown option '" + v.get<std::string>() + "' (the run's options: " + join(names, ", ") + ")");
    return static_cast<uint32_t>(it - names.begin());
  }

  Literal literal(const json& l, const std::string& where) const {
    if (!l.is_object()) fail(at(where), "a literal must be an object, got " + l.dump());
    if (l.contains("option")) return {Literal::available, option(l["option"], where), boolean(l, "available", at(where))};
    if (!l.contains("predicate") && !l.contains("id"))
      fail(at(where), "a literal names a predicate (\"predicate\": index or \"id\") or an option (\"option\", \"available\")");
    int64_t index = -1;
    if (l.contains("predicate")) {
      index = unsigned_of(l["predicate"], at(where), "'predicate'");
      if (index >= h_.predicate_count())
        fail(at(where), "predicate " + std::to_string(index) + " does not exist (the run has " +
                            std::to_string(h_.predicate_count()) + ", 0 to " + std::to_string(h_.predicate_count() - 1) + ")");
    }
    if (l.contains("id")) {
      if (!l["id"].is_string()) fail(at(where), "'id' must be a string, got " + l["id"].dump());
      const std::string id = l["id"];
      auto it = ids_.find(id);
      if (it == ids_.end()) fail(at(where), "unknown predicate id '" + id + "'");
      if (index < 0) {
        if (it->second < 0) fail(at(where), "predicate id '" + id + "' is not unique in this run; give its \"predicate\" index");
        index = it->second;
      } else if (h_.predicate_texts()[index].id != id) {
        fail(at(where), "predicate " + std::to_string(index) + " is '" + h_.predicate_texts()[index].id + "', not '" + id + "'");
      }
    }
    return {Literal::predicate, static_cast<uint32_t>(index), boolean(l, "value", at(where))};
  }

  std::vector<Literal> conjunction(const json& a, const std::string& where) const {
    if (!a.is_array()) fail(at(where), "expected an array of literals, got " + a.dump());
    std::vector<Literal> g;
    for (size_t i = 0; i < a.size(); ++i) {
      const Literal l = literal(a[i], where + ", literal " + std::to_string(i + 1));
      bool repeated = false;  // a repeated literal changes nothing
      for (const Literal& m : g)
        if (m.kind == l.kind && m.index == l.index) {
          if (m.value != l.value) fail(at(where), "it says " + describe(m) + " and " + describe(l) + ": it can never hold");
          repeated = true;
        }
      if (!repeated) g.push_back(l);
    }
    return g;
  }

  std::string describe(const Literal& l) const { return "'" + guard_text(h_, {l}) + "'"; }

 private:
  const Hierarchy& h_;
  std::string file_;
  std::map<std::string, int64_t> ids_;
};

// Is a rule with guard `later` for `option` decided by the earlier `rule` whenever it could decide?
bool shadows(const Rule& earlier, const std::vector<Literal>& later, uint32_t option) {
  for (const Literal& l : earlier.guard)
    if (std::find(later.begin(), later.end(), l) == later.end()) return false;
  // The earlier rule decides whenever its guard holds and its option may start.
  const Literal starts{Literal::available, earlier.option, true};
  return earlier.option == option || std::find(later.begin(), later.end(), starts) != later.end();
}

std::vector<std::string> wrap(const std::string& text, size_t width) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  std::string word, line;
  while (in >> word) {
    if (!line.empty() && line.size() + 1 + word.size() > width) lines.push_back(line), line.clear();
    line += (line.empty() ? "" : " ") + word;
  }
  if (!line.empty()) lines.push_back(line);
  return lines;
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

std::string guard_text(const Hierarchy& h, const std::vector<Literal>& g) {
  std::vector<std::string> parts;
  for (const Literal& l : g) {
    std::string s;
    if (l.kind == Literal::available) {
      s = h.option_names()[l.index] + " may start";
    } else {
      const auto& p = h.predicate_texts()[l.index];
      s = p.text.empty() ? p.id : p.text;
    }
    parts.push_back((l.value ? "" : "NOT ") + s);
  }
  return parts.empty() ? "TRUE" : join(parts, " AND ");
}

std::string guard_formula(const Hierarchy& h, const std::vector<Literal>& g) {
  std::vector<std::string> parts;
  for (const Literal& l : g)
    parts.push_back((l.value ? "" : "NOT ") +
                    (l.kind == Literal::available ? "may_start(" + h.option_names()[l.index] + ")" : "p" + std::to_string(l.index)));
  return parts.empty() ? "TRUE" : join(parts, " AND ");
}

json automaton_json(const Hierarchy& h, const Automaton& a, const SynthesisResult& s) {
  json states = json::array(), trans = json::array(), acc = json::array();
  for (uint32_t q = 0; q < a.states.size(); ++q) {
    const AutomatonState& st = a.states[q];
    json conds = json::array();
    for (const auto& [c, n] : st.conditions) {
      const std::vector<Literal> g = condition_literals(c);
      conds.push_back({{"literals", literals_json(h, g)}, {"text", guard_text(h, g)}, {"formula", guard_formula(h, g)}, {"visits", n}});
    }
    const DecisionList& d = st.decisions;
    json rules = json::array();
    for (const Rule& r : d.rules)
      rules.push_back({{"option", a.options[r.option]}, {"if", literals_json(h, r.guard)}, {"text", rule_text(h, r)},
                       {"formula", guard_formula(h, r.guard)}, {"decisions", r.decisions}, {"agreed", r.agreed}});
    json list = {{"rules", rules}, {"text", list_text(h, d)}};
    if (d.default_option >= 0)
      list["default"] = {{"option", a.options[d.default_option]}, {"decisions", d.default_decisions}, {"agreed", d.default_agreed}};
    states.push_back({{"id", q}, {"initial", q == a.initial}, {"accepting", st.accepting}, {"visits", st.visits},
                      {"conditions", conds}, {"decision_list", list}});
    if (st.accepting) acc.push_back(q);
    for (uint32_t o = 0; o < a.options.size(); ++o)
      if (a.transitions[q][o].first >= 0)
        trans.push_back({{"from", q}, {"option", a.options[o]}, {"to", a.transitions[q][o].first},
                         {"count", a.transitions[q][o].second}});
  }
  json focused = json::object();
  for (uint32_t o = 0; o < a.options.size() && o < s.focused.size(); ++o)
    focused[a.options[o]] = {{"predicates", s.focused[o].predicates}, {"formula", s.focused[o].formula},
                             {"text", s.focused[o].readable}};
  return {{"options", a.options}, {"initial", a.initial}, {"accepting", acc},  {"states", states},
          {"transitions", trans}, {"focused", focused},   {"traces", s.traces}, {"successes", s.successes},
          {"decisions", s.decisions}, {"fit", s.fit}};
}

Automaton load_automaton(const Hierarchy& h, const json& j, const std::string& file) {
  Reader rd(h, file);
  if (!j.is_object()) fail(file, "expected a JSON object (an automaton file), got " + std::string(j.type_name()));
  const json& opts = member(j, "options", file);
  std::vector<std::string> names;
  if (opts.is_array())
    for (const auto& o : opts)
      if (o.is_string()) names.push_back(o);
  if (!opts.is_array() || names.size() != opts.size() || names != h.option_names())
    fail(file, "'options' is " + opts.dump() + ", the run's options are [" + join(h.option_names(), ", ") + "]");
  Automaton a;
  a.options = names;
  const json& states = member(j, "states", file);
  if (!states.is_array() || states.empty()) fail(file, "'states' must be a non-empty array");
  std::map<uint32_t, uint32_t> index;  // state id -> position
  for (size_t i = 0; i < states.size(); ++i) {
    const json& s = states[i];
    const std::string w = "states[" + std::to_string(i) + "]";
    if (!s.is_object()) fail(rd.at(w), "a state must be an object");
    const uint32_t id = unsigned_of(member(s, "id", rd.at(w)), rd.at(w), "'id'");
    if (!index.emplace(id, static_cast<uint32_t>(i)).second) fail(rd.at(w), "a second state q" + std::to_string(id));
  }
  auto state_ref = [&](const json& v, const std::string& where) {
    const uint32_t id = unsigned_of(v, rd.at(where), "a state");
    auto it = index.find(id);
    if (it == index.end()) fail(rd.at(where), "there is no state q" + std::to_string(id));
    return it->second;
  };
  a.initial = state_ref(member(j, "initial", file), "'initial'");
  a.states.resize(states.size());
  for (size_t i = 0; i < states.size(); ++i) {
    const json& s = states[i];
    const std::string w = "state q" + s["id"].dump();
    AutomatonState& st = a.states[i];
    if (s.contains("accepting")) st.accepting = boolean(s, "accepting", rd.at(w));
    if (s.contains("initial") && boolean(s, "initial", rd.at(w)) != (a.initial == i))
      fail(rd.at(w), std::string("'initial' is ") + (a.initial == i ? "false" : "true") + " but the automaton's 'initial' is q" +
                         j["initial"].dump());
    if (s.contains("conditions")) {
      const json& cs = s["conditions"];
      if (!cs.is_array()) fail(rd.at(w), "'conditions' must be an array");
      for (size_t c = 0; c < cs.size(); ++c) {
        const std::string cw = w + ", condition " + std::to_string(c + 1);
        if (!cs[c].is_object()) fail(rd.at(cw), "a condition must be an object with 'literals'");
        Condition cond;
        for (const Literal& l : rd.conjunction(member(cs[c], "literals", rd.at(cw)), cw)) {
          if (l.kind == Literal::predicate) cond.predicates.push_back(l.index), cond.values.push_back(l.value);
          else (l.value ? cond.available : cond.unavailable).push_back(l.index);
        }
        const uint64_t n = cs[c].contains("visits") && is_count(cs[c]["visits"]) ? cs[c]["visits"].get<uint64_t>() : 0;
        st.conditions.emplace_back(cond, n);
      }
    }
    if (s.contains("visits") && is_count(s["visits"])) st.visits = s["visits"];
    const std::string lw = w + ", decision_list";
    const json& dl = member(s, "decision_list", rd.at(w));
    if (!dl.is_object()) fail(rd.at(lw), "must be an object with 'rules' and 'default'");
    DecisionList& d = st.decisions;
    if (dl.contains("rules")) {
      if (!dl["rules"].is_array()) fail(rd.at(lw), "'rules' must be an array");
      for (size_t r = 0; r < dl["rules"].size(); ++r) {
        const json& rule = dl["rules"][r];
        const std::string rw = w + ", rule " + std::to_string(r + 1);
        if (!rule.is_object()) fail(rd.at(rw), "a rule must be an object with 'option' and 'if'");
        Rule x;
        x.option = rd.option(member(rule, "option", rd.at(rw)), rw);
        x.guard = rd.conjunction(member(rule, "if", rd.at(rw)), rw);
        if (std::find(x.guard.begin(), x.guard.end(), Literal{Literal::available, x.option, false}) != x.guard.end())
          fail(rd.at(rw), "it can never decide: its guard says " + a.options[x.option] + " may not start");
        for (size_t e = 0; e < d.rules.size(); ++e)
          if (shadows(d.rules[e], x.guard, x.option))
            fail(rd.at(rw), "it can never decide: rule " + std::to_string(e + 1) + " (" + a.options[d.rules[e].option] + " IF " +
                                guard_text(h, d.rules[e].guard) + ") decides first whenever this guard holds");
        d.rules.push_back(std::move(x));
      }
    }
    if (!dl.contains("default")) fail(rd.at(lw), "there is no 'default' (the option when no rule applies)");
    const json& def = dl["default"];
    d.default_option = static_cast<int32_t>(rd.option(def.is_object() ? member(def, "option", rd.at(lw + ", default")) : def,
                                                      lw + ", default"));
    for (size_t e = 0; e < d.rules.size(); ++e)
      if (shadows(d.rules[e], {}, static_cast<uint32_t>(d.default_option)))
        fail(rd.at(lw + ", default"), "it can never decide: rule " + std::to_string(e + 1) + " (" +
                                          a.options[d.rules[e].option] + " IF TRUE) decides first whenever it could");
  }
  a.transitions.assign(a.states.size(), std::vector<std::pair<int32_t, uint64_t>>(a.options.size(), {-1, 0}));
  if (j.contains("transitions")) {
    const json& ts = j["transitions"];
    if (!ts.is_array()) fail(file, "'transitions' must be an array");
    for (size_t i = 0; i < ts.size(); ++i) {
      const json& t = ts[i];
      const std::string w = "transitions[" + std::to_string(i) + "]";
      if (!t.is_object()) fail(rd.at(w), "a transition must be an object with 'from', 'option' and 'to'");
      const uint32_t from = state_ref(member(t, "from", rd.at(w)), w + ", 'from'");
      const uint32_t o = rd.option(member(t, "option", rd.at(w)), w);
      const uint32_t to = state_ref(member(t, "to", rd.at(w)), w + ", 'to'");
      auto& slot = a.transitions[from][o];
      if (slot.first >= 0)
        fail(rd.at(w), "non-deterministic: state q" + t["from"].dump() + " already leaves on " + a.options[o] + " (to q" +
                           states[slot.first]["id"].dump() + "); one transition per state and option");
      slot = {static_cast<int32_t>(to), t.contains("count") && is_count(t["count"]) ? t["count"].get<uint64_t>() : 0};
    }
  }
  if (j.contains("accepting")) {
    const json& acc = j["accepting"];
    if (!acc.is_array()) fail(file, "'accepting' must be an array of states");
    std::set<uint32_t> listed;
    for (const auto& v : acc) listed.insert(state_ref(v, "'accepting'"));
    for (uint32_t q = 0; q < a.states.size(); ++q)
      if (listed.count(q) != static_cast<size_t>(a.states[q].accepting))
        fail(rd.at("state q" + states[q]["id"].dump()), std::string("'accepting' is ") + (a.states[q].accepting ? "true" : "false") +
                                                            " but the automaton's 'accepting' list " +
                                                            (listed.count(q) ? "has it" : "does not have it"));
  }
  return a;
}

Automaton load_automaton_file(const Hierarchy& h, const std::string& path) {
  std::ifstream f(path);
  if (!f) throw Error(path + ": cannot read the automaton file");
  json j;
  try {
    j = json::parse(f);
  } catch (const json::parse_error& e) {
    throw Error(path + ": not valid JSON: " + e.what());
  }
  return load_automaton(h, j, path);
}

std::string automaton_dot(const json& a, const std::string& title) {
  constexpr size_t kWidth = 44;  // characters per label line: the figure grows in lines, not width
  const auto lines = [&](const std::string& text, const std::string& first, const std::string& rest) {
    std::string o;
    const std::vector<std::string> w = wrap(text, kWidth);
    for (size_t i = 0; i < w.size(); ++i) o += (i ? rest : first) + dot_escape(w[i]) + "\\l";
    return o;
  };
  std::string d = "digraph automaton {\n  rankdir=LR;\n  label=\"" + dot_escape(title) +
                  "\";\n  labelloc=t;\n  node [shape=box, style=rounded, fontname=\"Helvetica\", fontsize=10];\n"
                  "  edge [fontname=\"Helvetica\", fontsize=10];\n  start [shape=point, label=\"\"];\n";
  const json& states = a.at("states");
  for (const auto& s : states) {
    const std::string q = "q" + s.at("id").dump();
    std::string label = q + (s.value("initial", false) ? "  (initial)" : "") + (s.value("accepting", false) ? "  task accomplished" : "") + "\\l";
    // One state: it is never left, so its conditions say nothing; it is its decision list.
    const json conds = states.size() > 1 ? s.value("conditions", json::array()) : json::array();
    for (size_t i = 0; i < conds.size() && i < 3; ++i) label += lines(conds[i].value("text", "?"), i ? "or   " : "when ", "     ");
    if (conds.size() > 3) label += "     (+" + std::to_string(conds.size() - 3) + " more)\\l";
    if (auto dl = s.find("decision_list"); dl != s.end() && dl->is_object()) {
      const json rules = dl->value("rules", json::array());
      for (size_t i = 0; i < rules.size(); ++i)
        label += lines((i ? "ELSE IF " : "IF ") + rules[i].value("text", "?") + " THEN " + rules[i].value("option", "?"), "", "    ");
      if (auto def = dl->find("default"); def != dl->end() && def->is_object())
        label += lines((rules.empty() ? "always " : "ELSE ") + def->value("option", "?"), "", "    ");
    }
    d += "  " + q + " [label=\"" + label + "\"" + (s.value("accepting", false) ? ", peripheries=2" : "") + "];\n";
  }
  d += "  start -> q" + a.at("initial").dump() + ";\n";
  // One edge per pair of states, labelled with every option that takes it.
  std::map<std::pair<std::string, std::string>, std::string> edges;
  for (const auto& t : a.value("transitions", json::array())) {
    std::string& l = edges[{t.at("from").dump(), t.at("to").dump()}];
    l += (l.empty() ? "" : "\\n") + dot_escape(t.value("option", "?")) + " (" + t.value("count", json(0)).dump() + ")";
  }
  for (const auto& [ft, label] : edges) d += "  q" + ft.first + " -> q" + ft.second + " [label=\"" + label + "\"];\n";
  return d + "}\n";
}

}  // namespace hilorl
