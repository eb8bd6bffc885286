// Hopcroft's minimisation against a brute-force minimiser (Moore's quadratic refinement on the
// completed automaton) on thousands of random DFAs.
#include <gtest/gtest.h>

#include <map>

#include "hilorl/core/dfa.hpp"
#include "hilorl/core/rng.hpp"

using namespace hilorl;

namespace {

Dfa random_dfa(Rng& rng, uint32_t n, uint32_t k, double p_missing, double p_accept) {
  Dfa d;
  d.states = n;
  d.symbols = k;
  d.initial = static_cast<uint32_t>(rng.next() % n);
  for (uint32_t q = 0; q < n; ++q) d.accepting.push_back(rng.uniform() < p_accept);
  for (uint32_t i = 0; i < n * k; ++i)
    d.delta.push_back(rng.uniform() < p_missing ? Dfa::kNone : static_cast<int32_t>(rng.next() % n));
  return d;
}

// Does the DFA accept the word? (A missing transition rejects.)
bool accepts(const Dfa& d, const std::vector<uint32_t>& word) {
  if (d.states == 0) return false;
  int32_t q = static_cast<int32_t>(d.initial);
  for (uint32_t c : word) {
    q = d.next(static_cast<uint32_t>(q), c);
    if (q == Dfa::kNone) return false;
  }
  return d.accepting[q];
}

// Moore: refine by (class, classes of successors) signatures until stable; the dead class and
// unreachable states are removed; result in canonical breadth-first order.
Dfa brute_force_minimise(const Dfa& in) {
  Dfa d = canonical(in);
  const uint32_t n = d.states, k = d.symbols, N = n + 1;
  auto succ = [&](uint32_t q, uint32_t c) -> uint32_t {
    if (q == n) return n;
    int32_t t = d.next(q, c);
    return t == Dfa::kNone ? n : static_cast<uint32_t>(t);
  };
  std::vector<uint32_t> cls(N);
  for (uint32_t q = 0; q < N; ++q) cls[q] = q < n && d.accepting[q];
  for (;;) {
    std::map<std::vector<uint32_t>, uint32_t> ids;
    std::vector<uint32_t> next(N);
    for (uint32_t q = 0; q < N; ++q) {
      std::vector<uint32_t> sig{cls[q]};
      for (uint32_t c = 0; c < k; ++c) sig.push_back(cls[succ(q, c)]);
      next[q] = ids.emplace(sig, static_cast<uint32_t>(ids.size())).first->second;
    }
    uint32_t before = *std::max_element(cls.begin(), cls.end()), after = static_cast<uint32_t>(ids.size()) - 1;
    cls = next;
    if (after == before) break;
  }
  // Quotient without the dead class.
  const uint32_t dead = cls[n];
  std::map<uint32_t, uint32_t> id;
  for (uint32_t q = 0; q < n; ++q)
    if (cls[q] != dead && !id.count(cls[q])) id[cls[q]] = static_cast<uint32_t>(id.size());
  Dfa out;
  out.symbols = k;
  if (n == 0 || cls[0] == dead) return out;
  out.states = static_cast<uint32_t>(id.size());
  out.accepting.assign(out.states, 0);
  out.delta.assign(size_t(out.states) * k, Dfa::kNone);
  for (uint32_t q = 0; q < n; ++q) {
    if (cls[q] == dead) continue;
    uint32_t s = id[cls[q]];
    out.accepting[s] = d.accepting[q];
    for (uint32_t c = 0; c < k; ++c) {
      uint32_t t = succ(q, c);
      out.delta[size_t(s) * k + c] = cls[t] == dead ? Dfa::kNone : static_cast<int32_t>(id[cls[t]]);
    }
  }
  out.initial = id[cls[0]];
  return canonical(out);
}

}  // namespace

TEST(Hopcroft, MatchesBruteForceOnThousandsOfRandomDfas) {
  Rng rng(12345);
  for (int trial = 0; trial < 4000; ++trial) {
    const uint32_t n = 1 + static_cast<uint32_t>(rng.next() % 40), k = 1 + static_cast<uint32_t>(rng.next() % 4);
    Dfa d = random_dfa(rng, n, k, rng.uniform() * 0.4, rng.uniform());
    Minimised h = hopcroft_minimise(d);
    Dfa b = brute_force_minimise(d);
    ASSERT_EQ(h.dfa.states, b.states) << "trial " << trial;
    // Both are in canonical breadth-first order: isomorphic means identical.
    ASSERT_EQ(h.dfa.delta, b.delta) << "trial " << trial;
    ASSERT_EQ(h.dfa.accepting, b.accepting) << "trial " << trial;
    for (int w = 0; w < 30; ++w) {
      std::vector<uint32_t> word(rng.next() % 12);
      for (auto& c : word) c = static_cast<uint32_t>(rng.next() % k);
      ASSERT_EQ(accepts(d, word), accepts(h.dfa, word)) << "trial " << trial;
    }
    // state_of maps every state that survives to a state with the same acceptance.
    for (uint32_t q = 0; q < n; ++q)
      if (h.state_of[q] != Dfa::kNone) {
        ASSERT_EQ(h.dfa.accepting[h.state_of[q]], d.accepting[q]);
      }
  }
}

TEST(Hopcroft, KnownExample) {
  // a* b over {a, b} with redundant states: 0 -a-> 1, 1 -a-> 0, 0 -b-> 2, 1 -b-> 3; 2, 3 accept.
  Dfa d;
  d.states = 4;
  d.symbols = 2;
  d.initial = 0;
  d.accepting = {0, 0, 1, 1};
  d.delta = {1, 2, 0, 3, Dfa::kNone, Dfa::kNone, Dfa::kNone, Dfa::kNone};
  Minimised m = hopcroft_minimise(d);
  EXPECT_EQ(m.dfa.states, 2u);
  EXPECT_EQ(m.state_of[0], m.state_of[1]);
  EXPECT_EQ(m.state_of[2], m.state_of[3]);
  EXPECT_TRUE(m.dfa.accepting[m.state_of[2]]);
}

TEST(Hopcroft, EmptyLanguageAndUnreachableStates) {
  Dfa d;
  d.states = 3;
  d.symbols = 1;
  d.initial = 0;
  d.accepting = {0, 0, 1};  // state 2 accepts but is unreachable
  d.delta = {1, 0, 2};
  Minimised m = hopcroft_minimise(d);
  EXPECT_EQ(m.dfa.states, 0u);
  EXPECT_EQ(m.state_of[2], Dfa::kNone);
}
