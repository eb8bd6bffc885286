// Deterministic finite automata over a small alphabet (the options), and their minimisation
// with Hopcroft's algorithm (O(n k log n) partition refinement).
#pragma once

#include <cstdint>
#include <vector>

namespace hilorl {

struct Dfa {
  static constexpr int32_t kNone = -1;
  uint32_t states = 0, symbols = 0;
  uint32_t initial = 0;
  std::vector<uint8_t> accepting;  // per state
  std::vector<int32_t> delta;      // states x symbols, kNone = no transition (partial DFA)
  int32_t next(uint32_t q, uint32_t c) const { return delta[size_t(q) * symbols + c]; }
};

struct Minimised {
  Dfa dfa;
  // For each state of the input: its state in the result, or kNone (unreachable, or unable to
  // reach an accepting state: equivalent to the implicit dead state, which is dropped).
  std::vector<int32_t> state_of;
};

// The minimal partial DFA of the same language: unreachable states and states that cannot reach
// acceptance are removed; states are numbered in breadth-first order from the initial state
// (symbols in order), so two equivalent automata minimise to identical structures.
Minimised hopcroft_minimise(const Dfa& dfa);

// Breadth-first renumbering from the initial state over the reachable states (the canonical form
// hopcroft_minimise returns; also used to compare automata for isomorphism).
Dfa canonical(const Dfa& dfa, std::vector<int32_t>* state_of = nullptr);

}  // namespace hilorl
