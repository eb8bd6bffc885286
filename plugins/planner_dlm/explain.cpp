// Focused-predicate extraction (HiLoRL section 3.1) and a formula that is faithful to the hard
// circuit.
//
// 1. Walk: every atom takes its argmax input; from the head back to the inputs each predicate
//    decomposes into its two chosen predicates of the layer before (the constant is TRUE,
//    FALSE when negated), giving a boolean formula per head input, folded for constants.
// 2. Head: with crisp inputs the head inputs c_h are 0 / 1 and option o wins when, for every
//    other option o', d_o' = (b_o - b_o') + sum_h (W_oh - W_o'h) c_h is > 0 (o' < o) or >= 0
//    (o' > o; argmax takes the lowest index on ties). Distinct head formulas become variables
//    (identical ones merge). The most relevant variables (largest max_o' |W_oh - W_o'h|) are
//    kept until the decision no longer depends on the rest: for every assignment of the kept
//    ones, d_o' stays on one side whatever the rest contribute. The decision is then an exact
//    boolean function of the kept variables.
// 3. Formula: when the kept formulas read at most 14 inputs, the decision is tabulated over
//    those inputs with the hard circuit and minimised (Quine-McCluskey prime implicants, greedy
//    cover) into a DNF over p<i>; P* = the inputs that DNF uses. Otherwise the DNF is over the
//    kept head formulas, each substituted in; P* = the inputs they read.
// If more than max_channels variables would be needed, the most relevant max_channels are
// used with the rest taken as 0, and the explanation is marked inexact.
#include <algorithm>
#include <bit>
#include <cmath>
#include <functional>
#include <iterator>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>

#include "dlm_model.hpp"

namespace hilorl::dlm {

namespace {

struct Node {
  int kind = 2;  // 0 FALSE, 1 TRUE, 2 an expression
  std::string text;
  std::vector<uint32_t> leaves;  // sorted input indices
};

Node constant(bool v) { return Node{v ? 1 : 0, v ? "TRUE" : "FALSE", {}}; }

std::vector<uint32_t> merge_leaves(const std::vector<uint32_t>& a, const std::vector<uint32_t>& b) {
  std::vector<uint32_t> r;
  std::set_union(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(r));
  return r;
}

Node negate(const Node& a) {
  if (a.kind != 2) return constant(a.kind == 0);
  if (a.text.rfind("NOT ", 0) == 0) return Node{2, a.text.substr(4), a.leaves};
  return Node{2, "NOT " + a.text, a.leaves};
}

Node op(bool is_and, const Node& a, const Node& b) {
  if (is_and) {
    if (a.kind == 0 || b.kind == 0) return constant(false);
    if (a.kind == 1) return b;
    if (b.kind == 1) return a;
  } else {
    if (a.kind == 1 || b.kind == 1) return constant(true);
    if (a.kind == 0) return b;
    if (b.kind == 0) return a;
  }
  if (a.text == b.text) return a;
  return Node{2, "(" + a.text + (is_and ? " AND " : " OR ") + b.text + ")", merge_leaves(a.leaves, b.leaves)};
}

struct Implicant {
  uint32_t bits, care;  // a literal for variable v when care has bit v: positive if bits has it
  bool operator<(const Implicant& o) const { return care != o.care ? care < o.care : bits < o.bits; }
};

// Prime implicants of the function true on `on` (over m variables), then a greedy cover.
std::vector<Implicant> minimise(const std::vector<uint32_t>& on, uint32_t m) {
  const uint32_t full = m == 32 ? ~0u : (1u << m) - 1;
  std::set<Implicant> cur;
  for (uint32_t t : on) cur.insert({t, full});
  std::vector<Implicant> primes;
  while (!cur.empty()) {
    std::set<Implicant> next, used;
    for (auto i = cur.begin(); i != cur.end(); ++i)
      for (auto j = std::next(i); j != cur.end() && j->care == i->care; ++j) {
        const uint32_t diff = i->bits ^ j->bits;
        if (std::popcount(diff) == 1) {
          next.insert({i->bits & ~diff, i->care & ~diff});
          used.insert(*i), used.insert(*j);
        }
      }
    for (const auto& i : cur)
      if (!used.count(i)) primes.push_back(i);
    cur.swap(next);
  }
  auto covers = [](const Implicant& p, uint32_t t) { return (t & p.care) == p.bits; };
  std::vector<Implicant> chosen;
  std::set<uint32_t> left(on.begin(), on.end());
  // Essential primes first: the only prime covering some minterm.
  for (uint32_t t : on) {
    const Implicant* only = nullptr;
    int count = 0;
    for (const auto& p : primes)
      if (covers(p, t)) ++count, only = &p;
    if (count == 1 && left.count(t)) {
      chosen.push_back(*only);
      for (auto it = left.begin(); it != left.end();) it = covers(*only, *it) ? left.erase(it) : std::next(it);
    }
  }
  while (!left.empty()) {
    const Implicant* best = nullptr;
    size_t best_n = 0;
    for (const auto& p : primes) {
      size_t n = 0;
      for (uint32_t t : left) n += covers(p, t);
      if (n > best_n || (n == best_n && best && std::popcount(p.care) < std::popcount(best->care)))
        best_n = n, best = &p;
    }
    chosen.push_back(*best);
    for (auto it = left.begin(); it != left.end();) it = covers(*best, *it) ? left.erase(it) : std::next(it);
  }
  return chosen;
}

// The DNF of the function true on `on` over m variables named by name(v); the variables it
// uses go to *used. "TRUE" / "FALSE" for constants.
template <class Name>
std::string dnf(const std::vector<uint32_t>& on, uint32_t m, Name&& name, std::vector<uint32_t>* used) {
  used->clear();
  if (on.empty()) return "FALSE";
  if (on.size() == (size_t{1} << m)) return "TRUE";
  std::vector<Implicant> terms = minimise(on, m);
  uint32_t mask = 0;
  std::string out;
  for (size_t t = 0; t < terms.size(); ++t) {
    std::string term;
    int lits = 0;
    for (uint32_t v = 0; v < m; ++v) {
      if (!(terms[t].care >> v & 1u)) continue;
      mask |= 1u << v;
      const std::string n = name(v);
      const std::string lit = (terms[t].bits >> v & 1u) ? n : (n.rfind("NOT ", 0) == 0 ? n.substr(4) : "NOT " + n);
      term += (lits++ ? " AND " : "") + lit;
    }
    if (lits > 1 && terms.size() > 1) term = "(" + term + ")";
    out += (t ? " OR " : "") + term;
  }
  for (uint32_t v = 0; v < m; ++v)
    if (mask >> v & 1u) used->push_back(v);
  return out;
}

constexpr size_t kMaxInputTable = 14;  // inputs tabulated directly (2^14 circuit evaluations)

}  // namespace

void Model::hard_head(const std::vector<std::vector<uint32_t>>& choice, std::vector<double>& x,
                      std::vector<double>& h) const {
  const uint32_t K = shape_.width, D = shape_.depth;
  std::vector<double> cur(x), nxt;
  cur[shape_.inputs] = 1.0;
  for (uint32_t l = 0; l < D; ++l) {
    nxt.assign(l + 1 < D ? cin_[l + 1] + 1 : head_in_, 0.0);
    for (uint32_t k = 0; k < K; ++k) {
      const double a0 = cur[choice[l][2 * k]];
      const double a1 = k >= K / 2 ? 1.0 - cur[choice[l][2 * k + 1]] : cur[choice[l][2 * k + 1]];
      const uint32_t q = k / (K / 4);
      nxt[k] = (q == 0 || q == 2) ? a0 * a1 : a0 + a1 - a0 * a1;
    }
    if (shape_.residual) std::copy(cur.begin(), cur.begin() + cin_[l], nxt.begin() + K);
    if (l + 1 < D) nxt[cin_[l + 1]] = 1.0;
    cur.swap(nxt);
  }
  h = cur;
}

Explanation Model::explain(uint32_t option, uint32_t max_channels) const {
  const uint32_t K = shape_.width, D = shape_.depth, n = shape_.options;
  if (option >= n) throw std::invalid_argument("DLM: option " + std::to_string(option) + " out of range (" + std::to_string(n) + " options)");
  if (n == 1) return Explanation{{}, "TRUE", true};  // a single option is always chosen

  std::vector<std::vector<uint32_t>> choice(D);
  for (uint32_t l = 0; l < D; ++l) {
    choice[l].resize(2 * K);
    hard_choices(l, choice[l].data());
  }
  std::vector<std::vector<std::optional<Node>>> memo(D, std::vector<std::optional<Node>>(K));
  // Entry i of layer l's input x~_l, and predicate k of layer l.
  std::function<Node(uint32_t, uint32_t)> input, channel;
  input = [&](uint32_t l, uint32_t i) -> Node {
    if (i == cin_[l]) return constant(true);
    if (l == 0) return Node{2, "p" + std::to_string(i), {i}};
    return i < K ? channel(l - 1, i) : input(l - 1, i - K);
  };
  channel = [&](uint32_t l, uint32_t k) -> Node {
    if (memo[l][k]) return *memo[l][k];
    Node a = input(l, choice[l][2 * k]);
    Node b = input(l, choice[l][2 * k + 1]);
    if (k >= K / 2) b = negate(b);
    const uint32_t q = k / (K / 4);
    memo[l][k] = op(q == 0 || q == 2, a, b);
    return *memo[l][k];
  };

  const double* W = params_.data() + head_off_;
  const double* bias = W + static_cast<size_t>(n) * head_in_;
  // Per other option o': base and per-variable coefficients of d_o'.
  std::vector<uint32_t> others;
  for (uint32_t o = 0; o < n; ++o)
    if (o != option) others.push_back(o);
  const size_t m_o = others.size();
  std::vector<double> base(m_o);
  for (size_t t = 0; t < m_o; ++t) base[t] = bias[option] - bias[others[t]];
  std::vector<Node> vars;
  std::vector<std::vector<double>> delta;  // [var][t]
  std::map<std::string, size_t> by_text;
  std::vector<uint32_t> var_head;  // a head input carrying each variable
  for (uint32_t i = 0; i < head_in_; ++i) {
    Node nd = i < K ? channel(D - 1, i) : input(D - 1, i - K);
    for (size_t t = 0; t < m_o; ++t) {
      const double d = W[static_cast<size_t>(option) * head_in_ + i] - W[static_cast<size_t>(others[t]) * head_in_ + i];
      if (nd.kind == 1) base[t] += d;
    }
    if (nd.kind != 2) continue;
    auto [it, fresh] = by_text.try_emplace(nd.text, vars.size());
    if (fresh) vars.push_back(nd), delta.emplace_back(m_o, 0.0), var_head.push_back(i);
    for (size_t t = 0; t < m_o; ++t)
      delta[it->second][t] += W[static_cast<size_t>(option) * head_in_ + i] - W[static_cast<size_t>(others[t]) * head_in_ + i];
  }
  std::vector<size_t> order(vars.size());
  std::vector<double> rel(vars.size(), 0.0);
  for (size_t v = 0; v < vars.size(); ++v) {
    order[v] = v;
    for (double d : delta[v]) rel[v] = std::max(rel[v], std::fabs(d));
  }
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return rel[a] > rel[b]; });
  while (!order.empty() && rel[order.back()] == 0) order.pop_back();

  auto wins = [&](size_t t, double d) { return others[t] < option ? d > 0 : d >= 0; };
  const uint32_t cap = std::min<uint32_t>(max_channels, 20);
  uint32_t m = 0;
  bool exact = false;
  for (;; ++m) {
    // Range of the contribution of the variables left out.
    std::vector<double> lo(m_o, 0.0), hi(m_o, 0.0);
    for (size_t r = m; r < order.size(); ++r)
      for (size_t t = 0; t < m_o; ++t) (delta[order[r]][t] < 0 ? lo[t] : hi[t]) += delta[order[r]][t];
    bool determined = true;
    for (uint32_t c = 0; c < (1u << m) && determined; ++c)
      for (size_t t = 0; t < m_o && determined; ++t) {
        double d = base[t];
        for (uint32_t v = 0; v < m; ++v)
          if (c >> v & 1u) d += delta[order[v]][t];
        determined = wins(t, d + lo[t]) == wins(t, d + hi[t]);
      }
    if (determined) {
      exact = true;
      break;
    }
    if (m == cap || m == order.size()) break;
  }

  auto decide = [&](auto&& value_of) {  // does o win when kept variable v has value_of(v)?
    for (size_t t = 0; t < m_o; ++t) {
      double d = base[t];
      for (uint32_t v = 0; v < m; ++v)
        if (value_of(v)) d += delta[order[v]][t];
      if (!wins(t, d)) return false;
    }
    return true;
  };
  Explanation ex;
  ex.exact = exact;
  std::vector<uint32_t> support;
  for (uint32_t v = 0; v < m; ++v) support = merge_leaves(support, vars[order[v]].leaves);

  if (support.size() <= kMaxInputTable) {
    // Few inputs: tabulate the decision over the inputs themselves (the hard circuit on every
    // assignment of the support) and minimise over them: the simplest faithful formula.
    std::vector<uint32_t> head_index(m);
    for (uint32_t v = 0; v < m; ++v) head_index[v] = var_head[order[v]];
    std::vector<double> x(cin_[0] + 1, 0.0), h;
    std::vector<uint32_t> on;
    for (uint32_t a = 0; a < (1u << support.size()); ++a) {
      for (size_t j = 0; j < support.size(); ++j) x[support[j]] = (a >> j) & 1u;
      hard_head(choice, x, h);
      if (decide([&](uint32_t v) { return h[head_index[v]] > 0.5; })) on.push_back(a);
    }
    ex.formula = dnf(on, static_cast<uint32_t>(support.size()),
                     [&](uint32_t j) { return "p" + std::to_string(support[j]); }, &ex.indices);
    for (auto& i : ex.indices) i = support[i];
    std::sort(ex.indices.begin(), ex.indices.end());
    return ex;
  }
  // Many inputs: tabulate over the kept head formulas and substitute them.
  std::vector<uint32_t> on;
  for (uint32_t c = 0; c < (1u << m); ++c)
    if (decide([&](uint32_t v) { return (c >> v) & 1u; })) on.push_back(c);
  std::vector<uint32_t> used;
  ex.formula = dnf(on, m, [&](uint32_t v) { return vars[order[v]].text; }, &used);
  for (uint32_t v : used) ex.indices = merge_leaves(ex.indices, vars[order[v]].leaves);
  return ex;
}

}  // namespace hilorl::dlm
