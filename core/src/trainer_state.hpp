// The trainer's own state and its stages' typed config, shared by the files that implement
// Trainer (trainer.cpp: orchestration and checkpoints; pretrain.cpp; planner_stage.cpp;
// evaluation.cpp).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hilorl/core/ppo.hpp"
#include "hilorl/core/selection.hpp"
#include "hilorl/core/trainer.hpp"

namespace hilorl {

// A run's stages. pretrained: the pool is trained and the run stopped there (pretrain only);
// finetune: the components came from another run (--from) and are evaluated before the joint
// stage fine-tunes them; refresher: a fine-tune's options pre-train again first
// (pretrain.fine_tune); flat: the flat baseline's only stage. A checkpoint stores the name.
enum class Stage { pretrain, pretrained, finetune, refresher, planner, joint, flat, done };
const char* name_of(Stage stage);

// Everything the core needs to continue a run bit-for-bit (components keep their own state).
// A checkpoint holds it as it is: each counter moves on when its unit of work is done, so the
// state at any checkpoint is where the run resumes.
struct Trainer::State {
  Stage stage = Stage::pretrain;
  uint32_t epoch = 0;              // within the stage: the epochs (pre-training: evaluations) done
  uint32_t skill = 0;              // pretrain: the skill being learned
  uint64_t skill_steps = 0;        // pretrain: steps on that skill, across its runs
  uint64_t env_steps = 0, episodes = 0;
  uint64_t rng = 0;                // PPO's minibatch shuffles
  std::vector<std::string> rows;   // the metrics CSV, without its header
  Selection selection;             // the stage's kept candidate and, with restarts, its start

  void write(sdk::Writer& w) const;
  static State read(sdk::Reader& r, uint32_t version);
};

// The pretrain section, typed (run_config.cpp has checked the ranges).
struct PretrainParams {
  uint64_t eval_every;         // steps between evaluations
  uint32_t episode_steps, eval_episodes, updates_per_step;
  double success;              // the target that ends a skill's training
  uint32_t confirm_episodes;   // fresh episodes that confirm a reached target (0: none)
  bool keep_best;
  Runs runs;                   // pretrain.restarts runs of pretrain.steps steps (the budget)
  uint32_t restart_episodes;   // the episodes a restarted skill's runs are compared on
  // pretrain.handover: per skill, the skills whose learned options hand over to it, in order.
  std::vector<std::vector<uint32_t>> handover;
  double handover_share;
  bool fine_tune;              // a fine-tune (--from) pre-trains its transferred options again first
  // `skills`: the hierarchy's option names (none for the flat baseline, which ignores handover).
  static PretrainParams from(const nlohmann::json& cfg, const std::vector<std::string>& skills);
};

// planner_training or joint, typed.
struct PlannerStageParams {
  bool joint;
  uint32_t episodes;           // per epoch
  Runs runs;                   // select.restarts runs of `epochs` epochs
  // Frozen (joint.train_planner false): only the options learn, as when fine-tuning them to a
  // changed environment under a trained planner (the paper's section 4.5).
  bool train_planner;
  bool reset_replay;           // joint: the options' replay buffers start empty
  uint32_t updates_per_step;   // joint: option updates per step each option acted
  SelectParams select;
  static PlannerStageParams from(const nlohmann::json& cfg, bool joint, const Hierarchy& h);
};

struct Trainer::Params {
  PretrainParams pretrain;
  PlannerStageParams planner, joint;  // hierarchical runs only
  PpoParams ppo;
  double success_threshold;           // ppo.success_threshold: an epoch that advances the schedule
};

// The mean critic loss of the option updates that ran (a policy may not update yet: warm-up).
struct CriticLoss {
  double sum = 0;
  uint32_t updates = 0;
  void add(const hlr_policy_stats& s) {
    if (s.updates) sum += s.critic_loss, ++updates;
  }
  void put(Metrics& m) const {
    if (updates) m["critic_loss"] = sum / updates;
  }
};

}  // namespace hilorl
