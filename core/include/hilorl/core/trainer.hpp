// The training stages over whatever components are loaded:
//   1. skill pre-training: each option policy learns its environment skill (the "pool");
//   2. planner training (Algorithm 1): options fixed, PPO on volley rewards (HiLoRL*);
//   3. joint training (Algorithms 1 + 2): every epoch updates both levels (HiLoRL);
// or the flat baseline (one policy on the environment reward, no planner). Each epoch ends
// with an atomic checkpoint; --resume continues bit-for-bit.
//
// Where each part lives: trainer.cpp (the stages in order, the flat baseline, the metrics CSV,
// checkpoints), pretrain.cpp (stage 1), planner_stage.cpp (stages 2 and 3), evaluation.cpp,
// selection.cpp (model selection and restarts).
#pragma once

#include <atomic>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hilorl/core/cluster.hpp"
#include "hilorl/core/evaluation.hpp"
#include "hilorl/core/hierarchy.hpp"
#include "hilorl/core/rng.hpp"
#include "hilorl/core/seed_streams.hpp"
#include "hilorl/core/volley.hpp"
#include "hilorl/cpp/serial.hpp"

namespace hilorl {

// One epoch's (or evaluation's) values for the metrics CSV and the progress display, by column.
using Metrics = std::map<std::string, double>;

struct Progress {
  std::string stage;
  uint32_t epoch = 0, epochs = 0;
  uint64_t env_steps = 0;
  double steps_per_second = 0, eta_seconds = 0;
  Metrics metrics;
};

struct TrainOptions {
  nlohmann::json config;     // resolved (run_config.hpp)
  std::string out_dir;
  bool no_joint = false;     // stop after planner training (HiLoRL*)
  bool flat = false;         // the flat baseline instead of the hierarchy
  bool resume = false;       // continue from out_dir/checkpoint.bin
  bool pretrain_only = false;
  std::string pool_dir;      // load pre-trained options from here instead of pre-training
  std::string from_run;      // fine-tune: start joint training from this run's trained components
  std::function<void(const Progress&)> progress;
  const std::atomic<bool>* interrupt = nullptr;  // set -> stop at the next episode, keep the last checkpoint
  // Data-parallel training: the ranks that share this run (null: this process alone). Each rank
  // rolls out a share of every epoch's episodes (the planner stage's, the validations' and the
  // evaluation's), every rank gets all of them and updates alike, and only rank 0 writes files;
  // the numbers are those of one rank.
  Cluster* cluster = nullptr;
};

// Thrown when TrainOptions::interrupt is set; the last checkpoint is intact.
struct Interrupted : Error {
  using Error::Error;
};

struct PlannerStageParams;
struct SelectParams;
enum class Stage;  // a run's stages (trainer_state.hpp)

class Trainer {
 public:
  Trainer(const Registry& registry, TrainOptions options);
  ~Trainer();
  // Run the remaining stages, then evaluate (eval.episodes) and write eval.json.
  EvalReport run();
  // Evaluate the current state over `episodes` seeded episodes (deterministic decisions); `kept`
  // (when given) receives the episodes themselves, each with its decisions.
  EvalReport evaluate(uint32_t episodes, std::vector<Episode>* kept = nullptr);
  // The environment seed of evaluation episode i is evaluation_seed() + i.
  uint64_t evaluation_seed() const;
  // The pre-training evaluation of option `skill`: the fraction of `episodes` seeded skill
  // episodes (deterministic actions) that reach the skill's done test; `stream` names their
  // seeds (the evaluation's, or pretrain.confirm_episodes' fresh ones).
  double skill_success(uint32_t skill, uint32_t episodes, uint64_t seeds = stream::kSkillEvaluation);
  // Option `skill` acting alone on `episodes` of the environment's own episodes (deterministic,
  // the episodes pretrain.restarts compares its runs on).
  EvalReport evaluate_option(uint32_t skill, uint32_t episodes);
  Hierarchy& hierarchy() { return *h_; }
  const nlohmann::json& config() const { return opt_.config; }
  const std::string& out_dir() const { return opt_.out_dir; }
  // Load the final (or latest) state of a run directory for evaluation or synthesis.
  static std::unique_ptr<Trainer> open_run(const Registry& registry, const std::string& run_dir, int workers);
  // What a checkpoint's payload (open_checkpoint's result) says before the components' state:
  // its format version, the config it was written with (JSON text), the stage and whether it is
  // a flat-baseline run. A truncated or malformed payload is an error naming `path`.
  struct CheckpointHeader {
    uint32_t version = 0;
    std::string config, stage;
    bool flat = false;
  };
  static CheckpointHeader read_checkpoint_header(const std::vector<uint8_t>& payload, const std::string& path);

 private:
  struct State;   // what a checkpoint holds (trainer_state.hpp)
  struct Params;  // the stages' config, typed

  // Stage 1 (pretrain.cpp).
  struct SkillRun;  // one run of one skill's pre-training
  void pretrain();
  SkillRun run_skill(Worker& w, uint32_t skill, uint32_t run, const std::atomic<bool>& cancel);
  std::vector<uint8_t> decide_skill(uint32_t skill, std::vector<SkillRun>& runs);
  double evaluate_skill(Worker& w, uint32_t skill, Metrics& m);
  double skill_success(Worker& w, uint32_t skill, uint32_t episodes, uint64_t seeds);
  uint64_t start_skill_episode(Worker& w, uint32_t skill, uint64_t seed, std::vector<double>& obs);
  void write_pool();
  void load_pool(const std::string& dir);
  // Stages 2 and 3 (planner_stage.cpp).
  struct StageRun;  // one run of a stage with restarts, trained on a scratch trainer
  // A scratch trainer: `parent`'s config and stages on a hierarchy of its own (`workers`
  // threads), writing no files; it trains runs of a stage with restarts side by side.
  Trainer(const Trainer& parent, int workers);
  void train_planner(bool joint);
  Metrics planner_epoch(const PlannerStageParams& p, uint32_t run, uint32_t within);
  StageRun train_run(const PlannerStageParams& p, uint32_t run, const std::vector<uint8_t>& start);
  void train_runs_side_by_side(const PlannerStageParams& p, const std::string& stage);
  void clear_replay();
  void restart(uint32_t run);
  std::vector<Episode> roll_out(const PlannerStageParams& p, uint32_t run, uint32_t within);
  Metrics update_planner(const PlannerStageParams& p, const std::vector<Episode>& episodes);
  double count_episodes(const std::vector<Episode>& episodes, Metrics& m);
  void update_options(const PlannerStageParams& p, const std::vector<Episode>& episodes, Metrics& m);
  void validate(const SelectParams& select, uint32_t epoch, Metrics& m);
  // The flat baseline (trainer.cpp).
  void train_flat();
  // Evaluation (evaluation.cpp).
  EvalReport evaluate_alone(Environment& env, Policy& policy, const std::string& name, uint64_t first_seed, uint32_t episodes);
  EvalReport evaluate_on(uint64_t first_seed, uint32_t episodes, std::vector<Episode>* kept = nullptr);
  // Episodes base_seed + i, i < count, rolled out by the ranks (trainer.cpp).
  std::vector<Episode> episodes(uint64_t base_seed, uint32_t count, VolleyMode mode);
  bool writes() const { return !scratch_ && (!opt_.cluster || opt_.cluster->rank() == 0); }
  // The run's bookkeeping and checkpoints (trainer.cpp).
  void enter(Stage next);
  Metrics means(const EvalReport& r) const;
  void record(const std::string& stage, uint32_t epoch, uint32_t epochs, const Metrics& m);
  void add_row(const std::string& stage, uint32_t epoch, const Metrics& values);
  void report(const std::string& stage, uint32_t epoch, uint32_t epochs, const Metrics& m);
  void check_interrupt() const;
  std::vector<uint8_t> snapshot();
  void restore(const std::vector<uint8_t>& snap);
  void save_checkpoint();
  void check_ranks_agree(const std::vector<uint8_t>& file);
  void load_checkpoint(const std::string& path);
  void save_components(sdk::Writer& w);
  void load_components(sdk::Reader& r, const std::string& path);
  void load_from_run(const std::string& run_dir);

  const Registry& registry_;
  TrainOptions opt_;
  std::unique_ptr<Hierarchy> h_;
  std::unique_ptr<Policy> flat_;
  std::unique_ptr<State> s_;
  std::unique_ptr<Params> p_;
  VolleyParams volley_{};
  uint64_t seed_ = 0;  // the config's seed
  // Pre-training: what a checkpoint holds for each option while workers train them.
  std::vector<std::vector<uint8_t>> pool_state_;
  std::vector<std::string> columns_;
  double started_ = 0;
  // The progress display's ETA is per stage (and per resumed stage): the stage on display, the
  // epoch it was at when it began, when that was (about the previous report's time), and the
  // previous report's time.
  std::string shown_stage_;
  uint32_t stage_first_epoch_ = 0;
  double stage_started_ = 0, last_report_ = 0;
  bool recording_decided_ = false;  // recording the rows of work done side by side (no ETA)
  bool scratch_ = false;            // a scratch trainer (writes nothing)
};

}  // namespace hilorl
