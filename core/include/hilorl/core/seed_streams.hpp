// The streams seeds are split into, Rng::derive(seed, stream), named in one place. The values
// are those every run has used: changing one changes every number of the runs it feeds. The
// per-skill and per-option streams are a base plus the index; the bases are spaced for at most
// kMaxSkills skills, and the hierarchy refuses an environment with more rather than let two
// streams coincide.
#pragma once

#include <cstdint>

namespace hilorl::stream {

// From a run's seed (the config's "seed").
inline constexpr uint64_t kPlanner = 2;            // the planner's initial parameters
inline constexpr uint64_t kCritic = 3;             // the critic's initial parameters
inline constexpr uint64_t kPpo = 4;                // PPO's minibatch shuffles
inline constexpr uint64_t kSkillEpisodes = 10;     // + skill: pre-training's episode seeds
inline constexpr uint64_t kPlannerEpisodes = 20;   // planner training's episode seeds
inline constexpr uint64_t kJointEpisodes = 30;     // joint training's episode seeds
inline constexpr uint64_t kFlatEpisodes = 40;      // the flat baseline's episode seeds
inline constexpr uint64_t kFlatPolicy = 50;        // the flat baseline's policy
inline constexpr uint64_t kOptions = 100;          // + option: the option policies
inline constexpr uint64_t kSkillEvaluation = 777;  // pre-training's skill evaluations
inline constexpr uint64_t kSkillConfirmation = 778; // their confirmations (pretrain.confirm_episodes)
inline constexpr uint64_t kAlone = 997;            // an option acting alone (restarted skills' scores)
inline constexpr uint64_t kValidation = 998;       // model selection's validation episodes
inline constexpr uint64_t kEvaluation = 999;       // the evaluation's episodes (and the report's frames)
inline constexpr uint64_t kSynthesis = 5000;       // the automaton's traces
inline constexpr uint64_t kReplay = 6000;          // the automaton replay's held-out episodes

// From an episode's seed.
inline constexpr uint64_t kDecisions = 7;          // sampling the planner's decisions
inline constexpr uint64_t kDecisionNoise = 1000;   // + decision: the planner's training noise

// Mixed into a pre-training episode's seed (XOR, not a derived stream): whether the episode
// starts from its skill's pretrain.handover chain.
inline constexpr uint64_t kHandoverDrawSalt = 0x3C6EF372FE94F82Bull;

// From a rollout's seed (hilorl rollout).
inline constexpr uint64_t kRolloutActions = 1;     // the random policy's actions
inline constexpr uint64_t kRolloutEpisodes = 1000; // + episode: the episode seeds

// The skills one environment may have: skill streams end below the next base.
inline constexpr uint32_t kMaxSkills = kPlannerEpisodes - kSkillEpisodes;
static_assert(kOptions + kMaxSkills <= kSkillEvaluation);

}  // namespace hilorl::stream
