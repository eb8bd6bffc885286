// The run report (report.hpp): a self-contained HTML page from a run directory's files.
#include "hilorl/core/report.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

#include <nlohmann/json.hpp>

#include "hilorl/core/checkpoint.hpp"
#include "hilorl/core/error.hpp"
#include "hilorl/core/hierarchy.hpp"
#include "hilorl/core/rng.hpp"
#include "hilorl/core/seed_streams.hpp"
#include "hilorl/core/trainer.hpp"
#include "hilorl/core/volley.hpp"

namespace hilorl {

namespace fs = std::filesystem;
using nlohmann::json;

// ------------------------------------------------------------------ frames

std::vector<ReportFrame> render_episode_frames(Hierarchy& h, const VolleyParams& p, uint64_t seed, uint32_t count) {
  Worker& w = h.master();
  if (count == 0 || !w.env->can_render()) return {};
  if (!w.planner) throw Error("render_episode_frames: the run has no planner (flat baseline)");
  // Pass 1: how many decisions the episode makes (evaluation is deterministic for a seed).
  uint32_t decisions = 0;
  VolleyHooks counter;
  counter.decide = [&](const double*, const uint32_t*, uint32_t choice) {
    ++decisions;
    return choice;
  };
  const Episode first = run_volley_episode(h, w, seed, VolleyMode::evaluate, p, &counter);
  // The step each decision is taken at (a volley may end early, at its option's done).
  std::vector<uint32_t> step_of(1, 0);
  for (const Volley& v : first.volleys) step_of.push_back(step_of.back() + v.steps);
  // Frame slots are the decisions 0..decisions-1 and the final state (slot `decisions`).
  std::vector<uint32_t> slots;
  for (uint32_t i = 0; i < count; ++i) {
    uint32_t s = count == 1 ? 0 : static_cast<uint32_t>(std::llround(static_cast<double>(i) * decisions / (count - 1)));
    if (slots.empty() || slots.back() != s) slots.push_back(s);
  }
  // Pass 2: render at the chosen decisions, before the chosen option acts.
  std::vector<ReportFrame> frames;
  uint32_t d = 0;
  size_t next = 0;
  VolleyHooks render;
  render.decide = [&](const double*, const uint32_t*, uint32_t choice) {
    if (next < slots.size() && slots[next] == d) {
      frames.push_back({step_of.at(d), h.option_names().at(choice), w.env->render_svg()});
      ++next;
    }
    ++d;
    return choice;
  };
  Episode ep = run_volley_episode(h, w, seed, VolleyMode::evaluate, p, &render);
  if (next < slots.size()) frames.push_back({ep.length, "", w.env->render_svg()});
  return frames;
}

// ------------------------------------------------------------------ small helpers

std::string html_escape(const std::string& s) {
  std::string o;
  o.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      case '\'': o += "&#39;"; break;
      default: o += c;
    }
  }
  return o;
}

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> cells(1);
  for (char c : line) {
    if (c == ',') cells.emplace_back();
    else if (c != '\r') cells.back() += c;
  }
  return cells;
}

namespace {

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

std::string inline_svg(const std::string& svg, const std::string& what) {
  size_t start = svg.find("<svg");
  size_t end = svg.rfind("</svg>");
  if (start == std::string::npos || end == std::string::npos || end < start)
    throw Error(what + ": not an SVG document (no <svg> ... </svg>)");
  std::string s = svg.substr(start, end + 6 - start);
  // The page must stay inert and offline: no scripts, handlers or external references.
  std::string l = lower(s);
  for (const char* bad : {"<script", "<foreignobject", "javascript:", "href=\"http", "href='http", "url(http", "@import"})
    if (l.find(bad) != std::string::npos) throw Error(what + ": the SVG contains '" + bad + "', refused in the report");
  // Event attributes (on...=) inside tags; text content is left alone.
  for (size_t lt = l.find('<'); lt != std::string::npos; lt = l.find('<', lt + 1)) {
    size_t gt = l.find('>', lt);
    if (gt == std::string::npos) break;
    for (size_t i = lt; i + 3 < gt; ++i) {
      if (!std::isspace(static_cast<unsigned char>(l[i])) || l[i + 1] != 'o' || l[i + 2] != 'n') continue;
      size_t j = i + 3;
      while (j < gt && std::isalpha(static_cast<unsigned char>(l[j]))) ++j;
      while (j < gt && std::isspace(static_cast<unsigned char>(l[j]))) ++j;
      if (j > i + 3 && j < gt && l[j] == '=') throw Error(what + ": the SVG has an event attribute, refused in the report");
    }
  }
  // An <img> needs the namespace; inline SVG does not mind it.
  size_t tag_end = s.find('>');
  if (s.substr(0, tag_end).find("xmlns=") == std::string::npos)
    s.insert(4, " xmlns=\"http://www.w3.org/2000/svg\"");
  return s;
}

namespace {

std::string fmt(double v) {
  if (!std::isfinite(v)) return std::isnan(v) ? "n/a" : (v > 0 ? "inf" : "-inf");
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

// An axis tick: thousands and millions of steps read better as 25k and 1.2M than as 2.5e+04.
std::string tick(double v) {
  char b[32];
  if (std::abs(v) >= 1e6) std::snprintf(b, sizeof b, "%gM", std::round(v / 1e3) / 1e3);
  else if (std::abs(v) >= 1e4) std::snprintf(b, sizeof b, "%gk", std::round(v) / 1e3);
  else return fmt(v);
  return b;
}

std::string num(double v) {  // an SVG coordinate
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", v);
  return b;
}

std::string base64(const std::string& in) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string o;
  o.reserve((in.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    uint32_t v = (uint8_t(in[i]) << 16) | (uint8_t(in[i + 1]) << 8) | uint8_t(in[i + 2]);
    o += t[v >> 18], o += t[(v >> 12) & 63], o += t[(v >> 6) & 63], o += t[v & 63];
  }
  if (i + 1 == in.size()) {
    uint32_t v = uint8_t(in[i]) << 16;
    o += t[v >> 18], o += t[(v >> 12) & 63], o += "==";
  } else if (i + 2 == in.size()) {
    uint32_t v = (uint8_t(in[i]) << 16) | (uint8_t(in[i + 1]) << 8);
    o += t[v >> 18], o += t[(v >> 12) & 63], o += t[(v >> 6) & 63], o += '=';
  }
  return o;
}

std::string svg_img(const std::string& svg, const std::string& what, const std::string& alt) {
  return "<img class=\"frame\" alt=\"" + html_escape(alt) + "\" src=\"data:image/svg+xml;base64," +
         base64(inline_svg(svg, what)) + "\">";
}

std::optional<std::string> read_text(const std::string& path) {
  if (!fs::is_regular_file(path)) return std::nullopt;
  std::vector<uint8_t> b = read_file(path);
  return std::string(b.begin(), b.end());
}

std::optional<json> read_json(const std::string& path) {
  auto t = read_text(path);
  if (!t) return std::nullopt;
  try {
    return json::parse(*t);
  } catch (const json::exception& e) {
    throw Error(path + ": not valid JSON: " + e.what());
  }
}

// A JSON value as text for a table cell; `path` names the file in errors.
double jnum(const json& j, const std::string& key, const std::string& path) {
  auto it = j.find(key);
  if (it == j.end() || !it->is_number()) throw Error(path + ": '" + key + "' missing or not a number");
  return it->get<double>();
}

std::string note(const std::string& text) { return "<p class=\"note\">" + html_escape(text) + "</p>\n"; }

// ------------------------------------------------------------------ learning curves

struct Series {
  std::vector<std::pair<double, double>> pts;  // (env_steps, value)
};

struct Stage {
  std::string name;
  std::map<std::string, Series> series;  // by column
  std::vector<std::string> order;        // columns in CSV order that have values
  size_t rows = 0;
};

// Round numbers for axis ticks: 1, 2 or 5 times a power of ten.
std::vector<double> nice_ticks(double lo, double hi, int target) {
  double span = hi - lo;
  double raw = span / std::max(1, target);
  double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * mag >= raw) {
      step = m * mag;
      break;
    }
  std::vector<double> t;
  for (double v = std::ceil(lo / step) * step; v <= hi + step * 1e-9; v += step) t.push_back(std::abs(v) < step * 1e-9 ? 0 : v);
  return t;
}

std::string line_plot(const std::string& title, const Series& s) {
  const double W = 300, H = 180, L = 48, R = 10, T = 22, B = 30;
  double x0 = s.pts.front().first, x1 = x0, y0 = s.pts.front().second, y1 = y0;
  for (auto [x, y] : s.pts) x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
  if (x1 - x0 <= 0) x0 -= 0.5, x1 += 0.5;
  if (y1 - y0 <= std::abs(y0) * 1e-12 + 1e-300) {  // flat: give it room around the value
    double pad = std::abs(y0) > 0 ? std::abs(y0) * 0.1 : 0.5;
    y0 -= pad, y1 += pad;
  }
  auto X = [&](double x) { return L + (x - x0) / (x1 - x0) * (W - L - R); };
  auto Y = [&](double y) { return H - B - (y - y0) / (y1 - y0) * (H - T - B); };
  std::string o = "<svg class=\"plot\" xmlns=\"http://www.w3.org/2000/svg\" width=\"" + num(W) + "\" height=\"" + num(H) +
                  "\" viewBox=\"0 0 " + num(W) + " " + num(H) + "\" role=\"img\" aria-label=\"" + html_escape(title) + "\">";
  o += "<text x=\"" + num(W / 2) + "\" y=\"14\" text-anchor=\"middle\" class=\"pt\">" + html_escape(title) + "</text>";
  o += "<rect x=\"" + num(L) + "\" y=\"" + num(T) + "\" width=\"" + num(W - L - R) + "\" height=\"" + num(H - T - B) +
       "\" class=\"frame\"/>";
  for (double v : nice_ticks(y0, y1, 4))
    o += "<line x1=\"" + num(L) + "\" x2=\"" + num(W - R) + "\" y1=\"" + num(Y(v)) + "\" y2=\"" + num(Y(v)) +
         "\" class=\"grid\"/><text x=\"" + num(L - 4) + "\" y=\"" + num(Y(v) + 3) + "\" text-anchor=\"end\" class=\"tk\">" +
         tick(v) + "</text>";
  for (double v : nice_ticks(x0, x1, 4))
    o += "<text x=\"" + num(X(v)) + "\" y=\"" + num(H - B + 12) + "\" text-anchor=\"" +
         (X(v) > W - R - 12 ? "end" : "middle") + "\" class=\"tk\">" + tick(v) + "</text>";
  o += "<text x=\"" + num(W - R) + "\" y=\"" + num(H - 4) + "\" text-anchor=\"end\" class=\"tk\">env steps</text>";
  std::string pts;
  for (auto [x, y] : s.pts) pts += num(X(x)) + "," + num(Y(y)) + " ";
  if (s.pts.size() > 1) o += "<polyline class=\"ln\" points=\"" + pts + "\"/>";
  if (s.pts.size() <= 60)
    for (auto [x, y] : s.pts)
      o += "<circle class=\"pn\" cx=\"" + num(X(x)) + "\" cy=\"" + num(Y(y)) + "\" r=\"2.5\"><title>" + fmt(x) +
           " steps: " + fmt(y) + "</title></circle>";
  return o + "</svg>";
}

std::string curves_section(const std::string& run_dir, std::vector<std::string>& stage_names) {
  const std::string path = run_dir + "/metrics.csv";
  auto text = read_text(path);
  if (!text) return note("No learning curves: " + path + " is absent.");
  std::istringstream in(*text);
  std::string line;
  if (!std::getline(in, line)) return note("No learning curves: " + path + " is empty.");
  std::vector<std::string> cols = split_csv_line(line);
  auto col = [&](const std::string& name) {
    auto it = std::find(cols.begin(), cols.end(), name);
    if (it == cols.end()) throw Error(path + ": no '" + name + "' column");
    return static_cast<size_t>(it - cols.begin());
  };
  const size_t c_stage = col("stage"), c_steps = col("env_steps"), c_epoch = col("epoch"), c_eps = col("episodes");
  std::vector<Stage> stages;
  size_t rows = 0;
  for (size_t ln = 2; std::getline(in, line); ++ln) {
    if (line.empty() || line == "\r") continue;
    std::vector<std::string> cells = split_csv_line(line);
    if (cells.size() != cols.size())
      throw Error(path + " line " + std::to_string(ln) + ": " + std::to_string(cells.size()) + " cells, the header has " +
                  std::to_string(cols.size()));
    auto value = [&](size_t c) -> std::optional<double> {
      if (cells[c].empty()) return std::nullopt;
      char* end = nullptr;
      double v = std::strtod(cells[c].c_str(), &end);
      if (end == cells[c].c_str() || *end != 0)
        throw Error(path + " line " + std::to_string(ln) + " column '" + cols[c] + "': '" + cells[c] + "' is not a number");
      return v;
    };
    auto x = value(c_steps);
    if (!x) throw Error(path + " line " + std::to_string(ln) + ": empty env_steps");
    auto it = std::find_if(stages.begin(), stages.end(), [&](const Stage& s) { return s.name == cells[c_stage]; });
    if (it == stages.end()) it = stages.insert(stages.end(), Stage{cells[c_stage], {}, {}, 0});
    for (size_t c = 0; c < cols.size(); ++c) {
      if (c == c_stage || c == c_steps || c == c_epoch || c == c_eps) continue;
      auto v = value(c);
      if (!v || !std::isfinite(*v)) continue;
      auto& s = it->series[cols[c]];
      if (s.pts.empty()) it->order.push_back(cols[c]);
      s.pts.emplace_back(*x, *v);
    }
    ++it->rows;
    ++rows;
  }
  if (rows == 0) return note("No learning curves yet: " + path + " has no rows.");
  std::string o;
  for (const Stage& st : stages) {
    stage_names.push_back(st.name);
    const size_t n = st.rows;
    o += "<section class=\"stage\"><h3>" + html_escape(st.name) + " <span class=\"dim\">(" + std::to_string(n) +
         (n == 1 ? " epoch" : " epochs") + ")</span></h3>\n<div class=\"plots\">";
    for (const auto& c : st.order) o += line_plot(c, st.series.at(c));
    o += "</div></section>\n";
  }
  return o;
}

// ------------------------------------------------------------------ evaluation

std::string stat_cells(const json& j, const std::string& key, const std::string& path) {
  auto it = j.find(key);
  if (it == j.end() || !it->is_object()) throw Error(path + ": '" + key + "' missing or not an object");
  double mean = jnum(*it, "mean", path + " " + key);
  auto ci = it->find("ci95");
  std::string interval = "";
  if (ci != it->end()) {
    if (!ci->is_array() || ci->size() != 2 || !(*ci)[0].is_number() || !(*ci)[1].is_number())
      throw Error(path + ": '" + key + ".ci95' is not [low, high]");
    interval = "[" + fmt((*ci)[0].get<double>()) + ", " + fmt((*ci)[1].get<double>()) + "]";
  }
  return "<td class=\"n\">" + fmt(mean) + "</td><td class=\"n\">" + interval + "</td>";
}

// A table of fractions per option with bars (absent or empty key: nothing).
std::string share_table(const json& j, const char* key, const char* title, const char* what, const std::string& path) {
  auto s = j.find(key);
  if (s == j.end() || !s->is_object() || s->empty()) return "";
  std::string o = std::string("<h3>") + title + " <span class=\"dim\">(" + what + ")</span></h3>\n<table class=\"share\"><tbody>\n";
  for (const auto& [k, v] : s->items()) {
    if (!v.is_number()) throw Error(path + ": " + key + "." + k + " is not a number");
    double f = std::clamp(v.get<double>(), 0.0, 1.0);
    o += "<tr><td>" + html_escape(k) + "</td><td class=\"n\">" + fmt(v.get<double>()) +
         "</td><td class=\"barcell\"><div class=\"bar\" style=\"width:" + num(100 * f) + "%\"></div></td></tr>\n";
  }
  return o + "</tbody></table>\n";
}

std::string eval_section(const std::string& run_dir) {
  const std::string path = run_dir + "/eval.json";
  auto j = read_json(path);
  if (!j) return note("No evaluation: " + path + " is absent (the run has not finished).");
  if (!j->is_object()) throw Error(path + ": expected a JSON object");
  std::string o = "<table class=\"eval\"><thead><tr><th>quantity</th><th>mean</th><th>95% interval</th></tr></thead><tbody>\n";
  o += "<tr><td>episodes</td><td class=\"n\">" + fmt(jnum(*j, "episodes", path)) + "</td><td></td></tr>\n";
  o += "<tr><td>return</td>" + stat_cells(*j, "mean_return", path) + "</tr>\n";
  o += "<tr><td>episode length</td>" + stat_cells(*j, "mean_length", path) + "</tr>\n";
  if (auto m = j->find("metrics"); m != j->end() && m->is_object())
    for (const auto& [k, v] : m->items()) o += "<tr><td>" + html_escape(k) + "</td>" + stat_cells(*m, k, path + " metrics") + "</tr>\n";
  if (j->contains("seconds"))
    o += "<tr><td>evaluation seconds</td><td class=\"n\">" + fmt(jnum(*j, "seconds", path)) + "</td><td></td></tr>\n";
  if (j->contains("steps_per_second"))
    o += "<tr><td>steps per second</td><td class=\"n\">" + fmt(jnum(*j, "steps_per_second", path)) + "</td><td></td></tr>\n";
  o += "</tbody></table>\n";
  o += share_table(*j, "option_share", "Option share", "fraction of evaluation steps each option acted", path);
  o += share_table(*j, "terminated_in", "Terminated in",
                   "fraction of evaluation episodes that ended (not at the step limit) while each option acted", path);
  return o;
}

// ------------------------------------------------------------------ automaton

std::string counts(const json& r) {
  if (!r.contains("decisions")) return "";
  return " <span class=\"dim\">(" + html_escape(r["decisions"].dump()) + " / " + html_escape(r.value("agreed", json()).dump()) +
         ")</span>";
}

// A state's decision list: IF guard THEN option, ELSE IF ..., ELSE default; the raw formula beside.
std::string decision_list_html(const json& state) {
  auto dl = state.find("decision_list");
  if (dl == state.end() || !dl->is_object()) return "<span class=\"dim\">no decision list</span>";
  std::string o = "<ol class=\"rules\">";
  const json rules = dl->value("rules", json::array());
  for (size_t i = 0; i < rules.size(); ++i) {
    const json& r = rules[i];
    o += "<li><span class=\"kw\">" + std::string(i ? "ELSE IF" : "IF") + "</span> <span class=\"guard\">" +
         html_escape(r.value("text", std::string("?"))) + "</span> <span class=\"kw\">THEN</span> <b>" +
         html_escape(r.value("option", std::string("?"))) + "</b>" + counts(r);
    if (r.contains("formula")) o += "<br><code class=\"dim\">" + html_escape(r.value("formula", std::string())) + "</code>";
    o += "</li>";
  }
  if (auto d = dl->find("default"); d != dl->end() && d->is_object())
    o += "<li><span class=\"kw\">" + std::string(rules.empty() ? "always" : "ELSE") + "</span> <b>" +
         html_escape(d->value("option", std::string("?"))) + "</b>" + counts(*d) + "</li>";
  return o + "</ol>";
}

std::string automaton_tables(const json& a, const std::string& path) {
  std::string o;
  auto states = a.find("states");
  if (states == a.end() || !states->is_array()) throw Error(path + ": 'states' missing or not an array");
  o += "<h3>States</h3>\n<p class=\"dim\">The automaton enters a state when one of its conditions holds after the "
       "transition's option; the state's decision list then chooses: the first rule whose guard holds and whose option "
       "may start, else the default. Counts: synthesis decisions the rule decided / of them as the planner.</p>\n"
       "<table class=\"states\"><thead><tr><th>state</th><th></th><th>visits</th><th>conditions (visits)</th>"
       "<th>decides</th></tr></thead><tbody>\n";
  for (const auto& s : *states) {
    if (!s.is_object() || !s.contains("id")) throw Error(path + ": a state without an id");
    std::string flags;
    if (s.value("initial", false)) flags += "initial ";
    if (s.value("accepting", false)) flags += "accepting";
    o += "<tr><td>q" + html_escape(s["id"].dump()) + "</td><td>" + flags + "</td><td class=\"n\">" +
         (s.contains("visits") ? html_escape(s["visits"].dump()) : "") + "</td><td>";
    auto conds = s.find("conditions");
    if (conds != s.end() && conds->is_array() && !conds->empty()) {
      // The most visited few in view, the rest folded (a state merged from many can have dozens).
      constexpr size_t kShown = 4;
      const auto item = [](const json& c) {
        return "<li>" + html_escape(c.value("text", std::string("?"))) + " <span class=\"dim\">(" +
               (c.contains("visits") ? html_escape(c["visits"].dump()) : "") + ")</span></li>";
      };
      o += "<ul class=\"conds\">";
      for (size_t i = 0; i < conds->size() && i < kShown; ++i) o += item((*conds)[i]);
      o += "</ul>";
      if (conds->size() > kShown) {
        o += "<details><summary>" + std::to_string(conds->size() - kShown) + " more</summary><ul class=\"conds\">";
        for (size_t i = kShown; i < conds->size(); ++i) o += item((*conds)[i]);
        o += "</ul></details>";
      }
    } else {
      o += "<span class=\"dim\">none recorded</span>";
    }
    o += "</td><td>" + decision_list_html(s) + "</td></tr>\n";
  }
  o += "</tbody></table>\n";
  if (auto t = a.find("transitions"); t != a.end() && t->is_array()) {
    o += "<h3>Transitions</h3>\n<table class=\"trans\"><thead><tr><th>from</th><th>option</th><th>to</th><th>count</th>"
         "</tr></thead><tbody>\n";
    for (const auto& e : *t)
      o += "<tr><td>q" + html_escape(e.value("from", json()).dump()) + "</td><td>" +
           html_escape(e.value("option", std::string("?"))) + "</td><td>q" + html_escape(e.value("to", json()).dump()) +
           "</td><td class=\"n\">" + html_escape(e.value("count", json()).dump()) + "</td></tr>\n";
    o += "</tbody></table>\n";
  }
  if (auto f = a.find("focused"); f != a.end() && f->is_object() && !f->empty()) {
    o += "<h3>Focused predicates per option</h3>\n<table class=\"focused\"><thead><tr><th>option</th><th>rule</th>"
         "<th>formula</th></tr></thead><tbody>\n";
    for (const auto& [k, v] : f->items())
      o += "<tr><td>" + html_escape(k) + "</td><td>" + html_escape(v.value("text", std::string())) + "</td><td><code>" +
           html_escape(v.value("formula", std::string())) + "</code></td></tr>\n";
    o += "</tbody></table>\n";
  }
  return o;
}

std::string automaton_section(const std::string& run_dir) {
  const std::string dir = run_dir + "/automaton";
  const std::string jpath = dir + "/automaton.json";
  auto a = read_json(jpath);
  auto svg = read_text(dir + "/automaton.svg");
  if (!a && !svg) return note("No automaton: run `hilorl automaton --run " + run_dir + "` to synthesise it.");
  std::string o;
  if (a) {
    if (!a->is_object()) throw Error(jpath + ": expected a JSON object");
    size_t n = a->contains("states") && (*a)["states"].is_array() ? (*a)["states"].size() : 0;
    o += "<p>Minimised automaton: " + std::to_string(n) + (n == 1 ? " state" : " states");
    if (a->contains("traces"))
      o += ", from " + html_escape((*a)["traces"].dump()) + " traces (" + html_escape(a->value("successes", json()).dump()) +
           " accepted)";
    if (auto u = read_json(dir + "/automaton_unminimised.json"); u && u->contains("states") && (*u)["states"].is_array())
      o += "; unminimised " + std::to_string((*u)["states"].size()) + ((*u)["states"].size() == 1 ? " state" : " states");
    o += ".</p>\n";
  }
  if (svg) o += "<div class=\"figure\">" + inline_svg(*svg, dir + "/automaton.svg") + "</div>\n";
  else o += note("No automaton figure: " + dir + "/automaton.svg is absent (install Graphviz and re-run `hilorl automaton`).");
  if (auto us = read_text(dir + "/automaton_unminimised.svg"))
    o += "<details><summary>Unminimised automaton</summary><div class=\"figure\">" +
         svg_img(*us, dir + "/automaton_unminimised.svg", "unminimised automaton") + "</div></details>\n";
  if (a) o += automaton_tables(*a, jpath);
  const std::string rpath = dir + "/replay.json";
  if (auto r = read_json(rpath)) {
    if (!r->is_object()) throw Error(rpath + ": expected a JSON object");
    o += "<h3>Replay <span class=\"dim\">(the automaton as the controller, on held-out episodes)</span></h3>\n<table "
         "class=\"replay\"><tbody>\n";
    o += "<tr><td>episodes</td><td class=\"n\">" + fmt(jnum(*r, "episodes", rpath)) + "</td></tr>\n";
    o += "<tr><td>agreement with the planner</td><td class=\"n\">" + fmt(jnum(*r, "agreement", rpath)) + "</td></tr>\n";
    if (r->contains("decisions")) {
      o += "<tr><td>decisions</td><td class=\"n\">" + fmt(jnum(*r, "decisions", rpath)) + "</td></tr>\n";
      o += "<tr><td>decided by no rule</td><td class=\"n\">" + fmt(jnum(*r, "undecided", rpath)) + "</td></tr>\n";
    }
    o += "<tr><td>success</td><td class=\"n\">" + fmt(jnum(*r, "success", rpath)) + "</td></tr>\n";
    o += "</tbody></table>\n";
    auto ctl = r->find("automaton"), pl = r->find("planner");
    if (ctl != r->end() && pl != r->end() && ctl->is_object() && pl->is_object()) {
      // The task metrics under the automaton's control against the planner's, same episodes.
      o += "<table class=\"compare\"><thead><tr><th></th><th>automaton</th><th>95 % CI</th><th>planner</th><th>95 % CI</th>"
           "<th></th></tr></thead><tbody>\n";
      const json within = r->value("within_planner_interval", json::object());
      const auto row = [&](const std::string& label, const json& a, const json& p, const std::string& key, const std::string& w) {
        const std::string note = within.contains(w) && within[w].is_boolean() && !within[w].get<bool>() ? "outside the planner's interval" : "";
        return "<tr><td>" + html_escape(label) + "</td>" + stat_cells(a, key, rpath + " automaton") + stat_cells(p, key, rpath + " planner") +
               "<td class=\"note\">" + note + "</td></tr>\n";
      };
      o += row("return", *ctl, *pl, "mean_return", "return");
      o += row("episode length", *ctl, *pl, "mean_length", "length");
      const json cm = ctl->value("metrics", json::object()), pm = pl->value("metrics", json::object());
      for (const auto& [k, v] : cm.items())
        if (pm.contains(k)) o += row(k, cm, pm, k, k);
      o += "</tbody></table>\n";
    } else if (auto m = r->find("metrics"); m != r->end() && m->is_object()) {
      o += "<table class=\"replay\"><tbody>\n";
      for (const auto& [k, v] : m->items())
        o += "<tr><td>" + html_escape(k) + "</td><td class=\"n\">" + (v.is_number() ? fmt(v.get<double>()) : html_escape(v.dump())) +
             "</td></tr>\n";
      o += "</tbody></table>\n";
    }
  }
  return "<div class=\"automaton\">" + o + "</div>\n";
}

// ------------------------------------------------------------------ frames

std::string frames_section(const ReportInputs& in) {
  if (in.frames.empty()) return note(in.frames_note.empty() ? "No frames rendered." : in.frames_note);
  std::string o = "<div class=\"frames\">";
  for (size_t i = 0; i < in.frames.size(); ++i) {
    const auto& f = in.frames[i];
    std::string cap = "step " + std::to_string(f.step) + (f.option.empty() ? " (final)" : " \xC2\xB7 " + f.option);
    o += "<figure>" + svg_img(f.svg, "frame " + std::to_string(i), cap) + "<figcaption>" + html_escape(cap) +
         "</figcaption></figure>";
  }
  return o + "</div>\n";
}

const char* kStyle = R"(
body{font-family:system-ui,-apple-system,"Segoe UI",Helvetica,Arial,sans-serif;margin:0 auto;max-width:1280px;padding:0 18px 40px;color:#222;background:#fff}
h1{font-size:1.5em;margin:18px 0 4px}h2{border-bottom:1px solid #ddd;padding-bottom:3px;margin-top:30px}h3{font-size:1.05em;margin:16px 0 6px}
nav a{margin-right:14px}.dim{color:#777;font-weight:normal}.note{color:#855;font-style:italic}
table{border-collapse:collapse;margin:6px 0 12px}th,td{border:1px solid #ddd;padding:3px 8px;text-align:left;vertical-align:top}
th{background:#f3f3f3}td.n{text-align:right;font-variant-numeric:tabular-nums}
td.barcell{width:220px}.bar{height:10px;background:#4a7fc1}
ul.conds{margin:0;padding-left:16px}ol.rules{margin:0;padding-left:20px}ol.rules .kw{color:#555;font-size:.85em}
ol.rules code{font-size:.8em;overflow-wrap:anywhere}.automaton td{overflow-wrap:anywhere}
.plots{display:flex;flex-wrap:wrap;gap:6px}
svg.plot{background:#fff}svg.plot .frame{fill:none;stroke:#bbb}svg.plot .grid{stroke:#eee}
svg.plot .ln{fill:none;stroke:#2c6db5;stroke-width:1.6}svg.plot .pn{fill:#2c6db5}
svg.plot .pt{font-size:12px;font-weight:600}svg.plot .tk{font-size:9px;fill:#555}
.figure{overflow-x:auto;margin:8px 0}.figure svg{max-width:100%;height:auto}
.frames{display:flex;flex-wrap:wrap;gap:10px}figure{margin:0;border:1px solid #ddd;padding:4px}
figure{max-width:100%}img.frame{display:block;max-width:min(100%,1000px);max-height:420px}figcaption{font-size:.85em;color:#555;text-align:center}
pre{background:#f7f7f7;padding:10px;overflow-x:auto;font-size:.85em}
)";

// Marks the page rendered (body data-rendered="ok") once it has loaded with no script error and
// every inline image decoded; the headless-browser test reads these attributes.
const char* kHeadScript =
    "window.hlrErrors=[];window.addEventListener('error',function(e){window.hlrErrors.push(String(e.message||'error'));},true);";
const char* kTailScript = R"(
window.addEventListener('load',function(){
  var imgs=document.images,broken=0;
  for(var i=0;i<imgs.length;i++){if(!imgs[i].complete||imgs[i].naturalWidth===0)broken++;}
  var b=document.body;
  b.dataset.svgs=String(document.querySelectorAll('svg').length);
  b.dataset.images=String(imgs.length);
  b.dataset.brokenImages=String(broken);
  // Layout: the automaton section's right edge against the page's, and its figure's scale.
  var sec=document.querySelector('div.automaton');
  if(sec){var right=0,els=sec.querySelectorAll('*');
    for(var k=0;k<els.length;k++){right=Math.max(right,els[k].getBoundingClientRect().right);}
    b.dataset.automatonRight=String(Math.ceil(right));
    b.dataset.pageWidth=String(document.documentElement.clientWidth);
    var fig=sec.querySelector('.figure svg');
    if(fig&&fig.width&&fig.width.baseVal&&fig.width.baseVal.value>0)
      b.dataset.automatonFigureScale=(fig.getBoundingClientRect().width/fig.width.baseVal.value).toFixed(3);}
  if(window.hlrErrors.length)b.dataset.errors=window.hlrErrors.join(' | ');
  b.dataset.rendered=(broken===0&&window.hlrErrors.length===0)?'ok':'failed';
});
)";

}  // namespace

std::string build_report_html(const std::string& run_dir, const ReportInputs& in) {
  std::optional<json> cfg = read_json(run_dir + "/config.json");
  std::string env_id = "?";
  if (cfg && cfg->is_object() && cfg->contains("env") && (*cfg)["env"].is_object())
    env_id = (*cfg)["env"].value("id", std::string("?"));
  std::vector<std::string> stages;
  const std::string curves = curves_section(run_dir, stages);
  std::string h = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
                  "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>hilorl report: " +
                  html_escape(env_id) + "</title>\n<style>" + kStyle + "</style>\n<script>" + kHeadScript + "</script>\n</head>\n<body>\n";
  h += "<h1>hilorl run report: " + html_escape(env_id) + "</h1>\n<p class=\"dim\">Run directory " + html_escape(run_dir);
  if (!stages.empty()) {
    h += "; stages:";
    for (const auto& s : stages) h += " " + html_escape(s);
  }
  h += ".</p>\n<nav><a href=\"#hlr-curves\">Learning curves</a><a href=\"#hlr-eval\">Evaluation</a>"
       "<a href=\"#hlr-automaton\">Automaton</a><a href=\"#hlr-frames\">Frames</a><a href=\"#hlr-config\">Config</a></nav>\n";
  h += "<h2 id=\"hlr-curves\">Learning curves</h2>\n" + curves;
  h += "<h2 id=\"hlr-eval\">Evaluation</h2>\n" + eval_section(run_dir);
  h += "<h2 id=\"hlr-automaton\">Automaton</h2>\n" + automaton_section(run_dir);
  h += "<h2 id=\"hlr-frames\">Environment frames</h2>\n" + frames_section(in);
  h += "<h2 id=\"hlr-config\">Config</h2>\n";
  if (cfg) h += "<details><summary>Resolved config (config.json)</summary><pre>" + html_escape(cfg->dump(2)) + "</pre></details>\n";
  else h += note("No config: " + run_dir + "/config.json is absent.");
  h += "<script>" + std::string(kTailScript) + "</script>\n</body>\n</html>\n";
  return h;
}

std::string write_report(const std::string& run_dir, const ReportInputs& in) {
  if (!fs::is_directory(run_dir)) throw Error("report: --run '" + run_dir + "' is not a directory");
  std::string path = run_dir + "/report.html";
  write_file_atomic(path, build_report_html(run_dir, in));
  return path;
}

std::string write_run_report(Trainer* t, const std::string& run_dir, uint32_t frames) {
  ReportInputs in;
  if (frames == 0) {
    in.frames_note = "Frames not requested (--frames 0).";
  } else if (!t) {
    in.frames_note = "No frames: the trained run could not be loaded.";
  } else {
    try {
      const VolleyParams vp = VolleyParams::from(t->config());
      // The first evaluation episode (Trainer::evaluate seeds its episodes the same way).
      in.frames = render_episode_frames(t->hierarchy(), vp, Rng::derive(t->config()["seed"], stream::kEvaluation), frames);
      if (in.frames.empty())
        in.frames_note = "No frames: " + t->config()["env"]["id"].get<std::string>() + " cannot render (no hilorl.env.render-svg/1).";
    } catch (const std::exception& e) {
      in.frames_note = std::string("No frames: ") + e.what();
      std::fprintf(stderr, "report: warning: %s\n", in.frames_note.c_str());
    }
  }
  return write_report(run_dir, in);
}

}  // namespace hilorl
