// Hopcroft's DFA minimisation (1971) over a refinable partition (the data structure of Valmari
// and Lehtinen): blocks are contiguous ranges of one array, so marking a state and splitting a
// block cost O(1) per state, and each state is processed O(k log n) times.
#include <algorithm>
#include <deque>
#include <numeric>

#include "hilorl/core/dfa.hpp"

namespace hilorl {

namespace {

// The states reachable from the initial one, renumbered breadth-first.
std::vector<int32_t> bfs_order(const Dfa& d) {
  std::vector<int32_t> id(d.states, Dfa::kNone);
  if (d.states == 0) return id;
  std::deque<uint32_t> queue{d.initial};
  id[d.initial] = 0;
  int32_t next = 1;
  while (!queue.empty()) {
    uint32_t q = queue.front();
    queue.pop_front();
    for (uint32_t c = 0; c < d.symbols; ++c) {
      int32_t t = d.next(q, c);
      if (t != Dfa::kNone && id[t] == Dfa::kNone) {
        id[t] = next++;
        queue.push_back(static_cast<uint32_t>(t));
      }
    }
  }
  return id;
}

// A partition of 0..n-1 into blocks, each a contiguous range of `elems`.
struct Partition {
  std::vector<uint32_t> elems, loc, blk, first, end, mid;
  explicit Partition(uint32_t n) : elems(n), loc(n), blk(n, 0) {
    std::iota(elems.begin(), elems.end(), 0u);
    std::iota(loc.begin(), loc.end(), 0u);
    first = {0};
    end = {n};
    mid = {0};
  }
  uint32_t blocks() const { return static_cast<uint32_t>(first.size()); }
  uint32_t size(uint32_t b) const { return end[b] - first[b]; }
  // Move q into the marked prefix of its block.
  void mark(uint32_t q, std::vector<uint32_t>& touched) {
    uint32_t b = blk[q], i = loc[q], j = mid[b];
    if (i < j) return;  // already marked
    if (j == first[b]) touched.push_back(b);
    std::swap(elems[i], elems[j]);
    loc[elems[i]] = i;
    loc[elems[j]] = j;
    ++mid[b];
  }
  // Split b into its marked prefix (a new block, returned) and the rest (keeps id b); returns
  // b itself when the block is entirely marked (no split).
  uint32_t split(uint32_t b) {
    if (mid[b] == end[b]) {
      mid[b] = first[b];
      return b;
    }
    uint32_t nb = blocks();
    first.push_back(first[b]);
    end.push_back(mid[b]);
    mid.push_back(first[b]);
    for (uint32_t i = first[nb]; i < end[nb]; ++i) blk[elems[i]] = nb;
    first[b] = mid[b];
    return nb;
  }
};

}  // namespace

Dfa canonical(const Dfa& d, std::vector<int32_t>* state_of) {
  std::vector<int32_t> id = bfs_order(d);
  uint32_t n = 0;
  for (int32_t v : id) n += v != Dfa::kNone;
  Dfa out;
  out.states = n;
  out.symbols = d.symbols;
  out.initial = 0;
  out.accepting.assign(n, 0);
  out.delta.assign(size_t(n) * d.symbols, Dfa::kNone);
  for (uint32_t q = 0; q < d.states; ++q) {
    if (id[q] == Dfa::kNone) continue;
    out.accepting[id[q]] = d.accepting[q];
    for (uint32_t c = 0; c < d.symbols; ++c) {
      int32_t t = d.next(q, c);
      out.delta[size_t(id[q]) * d.symbols + c] = t == Dfa::kNone ? Dfa::kNone : id[t];
    }
  }
  if (state_of) *state_of = id;
  return out;
}

Minimised hopcroft_minimise(const Dfa& input) {
  Minimised result;
  result.state_of.assign(input.states, Dfa::kNone);
  result.dfa.symbols = input.symbols;
  if (input.states == 0) return result;

  // 1. Reachable part, completed with an explicit dead state (index n) where transitions are missing.
  std::vector<int32_t> reach;
  Dfa d = canonical(input, &reach);
  const uint32_t n = d.states, k = d.symbols, N = n + 1, dead = n;
  std::vector<uint32_t> delta(size_t(N) * k);
  for (uint32_t q = 0; q < N; ++q)
    for (uint32_t c = 0; c < k; ++c) {
      int32_t t = q < n ? d.next(q, c) : Dfa::kNone;
      delta[size_t(q) * k + c] = t == Dfa::kNone ? dead : static_cast<uint32_t>(t);
    }
  // Inverse transitions, grouped by (target, symbol).
  std::vector<uint32_t> inv_start(size_t(N) * k + 1, 0), inv(size_t(N) * k);
  for (uint32_t q = 0; q < N; ++q)
    for (uint32_t c = 0; c < k; ++c) ++inv_start[size_t(delta[size_t(q) * k + c]) * k + c + 1];
  for (size_t i = 1; i < inv_start.size(); ++i) inv_start[i] += inv_start[i - 1];
  {
    std::vector<uint32_t> fill(inv_start.begin(), inv_start.end() - 1);
    for (uint32_t q = 0; q < N; ++q)
      for (uint32_t c = 0; c < k; ++c) inv[fill[size_t(delta[size_t(q) * k + c]) * k + c]++] = q;
  }

  // 2. Initial partition {accepting, rest}; the worklist holds (block, symbol) splitters.
  Partition P(N);
  std::vector<uint32_t> touched;
  for (uint32_t q = 0; q < n; ++q)
    if (d.accepting[q]) P.mark(q, touched);
  uint32_t acc = touched.empty() ? 0 : P.split(0);
  touched.clear();
  std::vector<std::pair<uint32_t, uint32_t>> work;
  std::vector<std::vector<uint8_t>> in_work(N, std::vector<uint8_t>(k, 0));
  auto push = [&](uint32_t b, uint32_t c) {
    if (!in_work[b][c]) in_work[b][c] = 1, work.emplace_back(b, c);
  };
  if (P.blocks() == 2) {
    uint32_t smaller = P.size(acc) <= P.size(0) ? acc : 0;
    for (uint32_t c = 0; c < k; ++c) push(smaller, c);
  }
  // 3. Refine until no splitter splits a block.
  std::vector<uint32_t> X;
  while (!work.empty()) {
    auto [A, c] = work.back();
    work.pop_back();
    in_work[A][c] = 0;
    X.clear();
    for (uint32_t i = P.first[A]; i < P.end[A]; ++i) {
      uint32_t t = P.elems[i];
      for (uint32_t j = inv_start[size_t(t) * k + c]; j < inv_start[size_t(t) * k + c + 1]; ++j) X.push_back(inv[j]);
    }
    for (uint32_t q : X) P.mark(q, touched);
    for (uint32_t Y : touched) {
      uint32_t Y1 = P.split(Y);
      if (Y1 == Y) continue;
      for (uint32_t s = 0; s < k; ++s) {
        if (in_work[Y][s]) push(Y1, s);
        else push(P.size(Y1) <= P.size(Y) ? Y1 : Y, s);
      }
    }
    touched.clear();
  }

  // 4. The quotient without the dead block (states equivalent to dead cannot reach acceptance).
  const uint32_t dead_block = P.blk[dead];
  Dfa q;
  q.symbols = k;
  std::vector<int32_t> block_state(P.blocks(), Dfa::kNone);
  uint32_t m = 0;
  for (uint32_t b = 0; b < P.blocks(); ++b)
    if (b != dead_block) block_state[b] = static_cast<int32_t>(m++);
  q.states = m;
  q.accepting.assign(m, 0);
  q.delta.assign(size_t(m) * k, Dfa::kNone);
  for (uint32_t s = 0; s < n; ++s) {
    int32_t bs = block_state[P.blk[s]];
    if (bs == Dfa::kNone) continue;
    q.accepting[bs] = d.accepting[s];
    for (uint32_t c = 0; c < k; ++c) q.delta[size_t(bs) * k + c] = block_state[P.blk[delta[size_t(s) * k + c]]];
  }
  if (block_state[P.blk[0]] == Dfa::kNone) return result;  // the language is empty
  q.initial = static_cast<uint32_t>(block_state[P.blk[0]]);
  std::vector<int32_t> canon;
  result.dfa = canonical(q, &canon);
  for (uint32_t s = 0; s < input.states; ++s) {
    if (reach[s] == Dfa::kNone) continue;
    int32_t bs = block_state[P.blk[reach[s]]];
    result.state_of[s] = bs == Dfa::kNone ? Dfa::kNone : canon[bs];
  }
  return result;
}

}  // namespace hilorl
