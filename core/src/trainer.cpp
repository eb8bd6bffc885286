#include "hilorl/core/trainer.hpp"

#include <algorithm>
#include <filesystem>
#include <sstream>

#include "hilorl/core/checkpoint.hpp"
#include "hilorl/core/run_config.hpp"
#include "hilorl/cpp/config.hpp"
#include "trainer_state.hpp"

namespace fs = std::filesystem;

namespace hilorl {

namespace {

std::string fmt(double v) {
  std::ostringstream o;
  o.precision(10);
  o << v;
  return o.str();
}

constexpr uint32_t kStateMagic = 0x54534C48;  // "HLST"
// 2 added the kept best state, 3 the start state of restarts, 4 the kept state's shortfall from
// select's bounds; 1 to 3 still read.
constexpr uint32_t kStateVersion = 4;

uint32_t read_state_header(sdk::Reader& r) {
  if (r.get<uint32_t>() != kStateMagic) r.fail("not a hilorl checkpoint (bad magic)");
  const uint32_t v = r.get<uint32_t>();
  if (v < 1 || v > kStateVersion)
    r.fail("unsupported format version " + std::to_string(v) + " (this build reads 1 to " + std::to_string(kStateVersion) + ")");
  return v;
}

constexpr std::pair<Stage, const char*> kStageNames[] = {
    {Stage::pretrain, "pretrain"}, {Stage::pretrained, "pretrained"}, {Stage::finetune, "finetune"}, {Stage::refresher, "refresher"}, {Stage::planner, "planner"},
    {Stage::joint, "joint"},       {Stage::flat, "flat"},             {Stage::done, "done"}};

Stage read_stage(sdk::Reader& r) {
  const std::string name = r.get_string();
  for (const auto& [s, n] : kStageNames)
    if (name == n) return s;
  r.fail("unknown stage '" + sdk::excerpt(name) + "'");
}

}  // namespace

const char* name_of(Stage stage) {
  for (const auto& [s, name] : kStageNames)
    if (s == stage) return name;
  return "unknown";
}

void Trainer::State::write(sdk::Writer& w) const {
  w.put_string(name_of(stage));
  w.put(epoch);
  w.put(skill);
  w.put(skill_steps);
  w.put(env_steps);
  w.put(episodes);
  w.put(rng);
  w.put<uint64_t>(rows.size());
  for (const auto& r : rows) w.put_string(r);
  selection.write(w);
}

Trainer::State Trainer::State::read(sdk::Reader& r, uint32_t version) {
  State s;
  s.stage = read_stage(r);
  s.epoch = r.get<uint32_t>();
  s.skill = r.get<uint32_t>();
  s.skill_steps = r.get<uint64_t>();
  s.env_steps = r.get<uint64_t>();
  s.episodes = r.get<uint64_t>();
  s.rng = r.get<uint64_t>();
  const uint64_t rows = r.get<uint64_t>();
  for (uint64_t i = 0; i < rows; ++i) s.rows.push_back(r.get_string());
  s.selection.read(r, version);
  return s;
}

Trainer::Trainer(const Registry& registry, TrainOptions options)
    : registry_(registry), opt_(std::move(options)), s_(std::make_unique<State>()) {
  const auto& cfg = opt_.config;
  const int workers = cfg["workers"].get<int>();
  h_ = std::make_unique<Hierarchy>(registry_, cfg, workers, !opt_.flat);
  if (opt_.flat) {
    const hlr_env_spec& spec = h_->master().env->spec();
    flat_ = std::make_unique<Policy>(registry_.get(cfg["policy"]["id"], HLR_KIND_POLICY), cfg["policy"]["config"].dump(),
                                     registry_.host(), spec.observation, spec.action, Rng::derive(cfg["seed"], stream::kFlatPolicy));
    s_->stage = Stage::flat;
  }
  seed_ = cfg["seed"].get<uint64_t>();
  s_->rng = Rng::derive(cfg["seed"], stream::kPpo);
  columns_ = {"stage", "epoch", "env_steps", "episodes", "mean_return", "mean_length", "success"};
  for (const auto& m : h_->metric_names()) columns_.push_back("m_" + m);
  for (const char* c : {"skill_success", "confirm_success", "policy_loss", "value_loss", "entropy", "approx_kl", "temperature", "critic_loss",
                        "alone_return", "val_return", "val_success"})
    columns_.push_back(c);
  for (const auto& m : h_->metric_names()) columns_.push_back("val_m_" + m);
  fs::create_directories(opt_.out_dir);
  std::string ckpt = opt_.out_dir + "/checkpoint.bin";
  if (opt_.resume) {
    if (!fs::exists(ckpt)) throw Error("--resume: no checkpoint at " + ckpt);
    load_checkpoint(ckpt);
  } else {
    if (writes()) write_file_atomic(opt_.out_dir + "/config.json", cfg.dump(2) + "\n");
    if (!opt_.from_run.empty()) {
      if (opt_.flat) throw Error("--from: fine-tuning needs a hierarchical run, not --flat");
      load_from_run(opt_.from_run);
      s_->stage = Stage::finetune;
    } else if (!opt_.pool_dir.empty() && !opt_.flat) {
      load_pool(opt_.pool_dir);
      s_->stage = Stage::planner;
    }
  }
  // Every key that depends on others or on the environment, before any work.
  p_ = std::make_unique<Params>();
  p_->pretrain = PretrainParams::from(cfg, h_->option_names());
  if (!opt_.flat) {
    p_->planner = PlannerStageParams::from(cfg, false, *h_);
    p_->joint = PlannerStageParams::from(cfg, true, *h_);
  }
  p_->ppo = PpoParams::from(cfg["ppo"]);
  p_->success_threshold = cfg["ppo"]["success_threshold"];
  volley_ = VolleyParams::from(cfg);
  started_ = stage_started_ = last_report_ = now_seconds();
}

Trainer::Trainer(const Trainer& parent, int workers)
    : registry_(parent.registry_), opt_(parent.opt_), s_(std::make_unique<State>()), p_(std::make_unique<Params>(*parent.p_)) {
  opt_.progress = nullptr;
  opt_.cluster = nullptr;
  h_ = std::make_unique<Hierarchy>(registry_, opt_.config, workers, true);
  volley_ = parent.volley_;
  seed_ = parent.seed_;
  columns_ = parent.columns_;
  scratch_ = true;
  s_->stage = parent.s_->stage;
}

Trainer::~Trainer() = default;

// The stages in order, each from where a resumed run left it; every change of stage is
// checkpointed before the next begins.
EvalReport Trainer::run() {
  if (opt_.flat) {
    if (s_->stage == Stage::flat) train_flat();
  } else {
    if (s_->stage == Stage::finetune) {
      // The transferred components, before any fine-tuning (Table 5's "before").
      EvalReport before = evaluate(opt_.config["eval"]["episodes"]);
      if (writes()) write_file_atomic(opt_.out_dir + "/eval_before.json", before.to_json().dump(2) + "\n");
      // The options' replay buffers hold the old environment's transitions: a refresher starts
      // them empty.
      if (p_->pretrain.fine_tune) clear_replay();
      enter(p_->pretrain.fine_tune ? Stage::refresher : Stage::joint);
    }
    if (s_->stage == Stage::refresher) {
      // Stage 1 again, from the transferred options, on the changed environment.
      pretrain();
      enter(Stage::joint);
    }
    if (s_->stage == Stage::pretrain) {
      if (s_->skill == 0 && s_->skill_steps == 0 && s_->epoch == 0) save_checkpoint();
      pretrain();
      enter(opt_.pretrain_only ? Stage::pretrained : Stage::planner);
    }
    if (opt_.pretrain_only) return EvalReport{};
    if (s_->stage == Stage::pretrained) s_->stage = Stage::planner;
    if (s_->stage == Stage::planner) {
      train_planner(false);
      enter(opt_.no_joint ? Stage::done : Stage::joint);
    }
    if (s_->stage == Stage::joint && !opt_.no_joint) {
      train_planner(true);
      s_->epoch = 0;
    }
  }
  s_->stage = Stage::done;
  save_checkpoint();
  EvalReport rep = evaluate(opt_.config["eval"]["episodes"]);
  if (writes()) write_file_atomic(opt_.out_dir + "/eval.json", rep.to_json().dump(2) + "\n");
  return rep;
}

void Trainer::enter(Stage next) {
  s_->stage = next;
  s_->epoch = 0;
  save_checkpoint();
}

// ------------------------------------------------------------------ the flat baseline

// One policy on the environment's reward, learning at every step; evaluated every
// flat.eval_every steps (at the end of the episode that reaches them).
void Trainer::train_flat() {
  const auto& fc = opt_.config["flat"];
  const uint64_t budget = fc["steps"], eval_every = fc["eval_every"];
  const uint32_t updates = fc["updates_per_step"];
  const uint32_t evaluations = static_cast<uint32_t>((budget + eval_every - 1) / eval_every);
  Environment& env = *h_->master().env;
  std::vector<double> obs(h_->obs_dim());
  Acting acting;
  acting.explore = true;
  acting.on_step = [&](const StepView& s) {
    flat_->observe(s.obs, s.act, s.result.reward, s.next, s.result.terminated);
    flat_->update(updates);
    ++s_->env_steps;
  };
  while (s_->env_steps < budget) {
    const uint64_t chunk_end = std::min<uint64_t>(budget, s_->env_steps + eval_every);
    while (s_->env_steps < chunk_end) {
      check_interrupt();
      env.reset(Rng::derive(opt_.config["seed"], stream::kFlatEpisodes) + s_->episodes, obs.data());
      flat_->episode_start();
      ++s_->episodes;
      run_policy(env, *flat_, obs, acting);
    }
    const Metrics m = means(evaluate(p_->pretrain.eval_episodes));
    ++s_->epoch;
    record(name_of(Stage::flat), s_->epoch, evaluations, m);
    if (s_->env_steps < budget) save_checkpoint();
  }
}

// ------------------------------------------------------------------ the metrics CSV and progress

// An evaluation's means by CSV column: the return, the length, every metric and the success rate
// (where the environment measures one).
Metrics Trainer::means(const EvalReport& r) const {
  Metrics m{{"mean_return", r.ret.mean}, {"mean_length", r.length.mean}};
  for (const auto& [k, v] : r.metrics) m["m_" + k] = v.mean;
  if (h_->success_metric() >= 0) m["success"] = r.metrics.at(h_->metric_names()[h_->success_metric()]).mean;
  return m;
}

// An epoch's row in the metrics CSV and its line on the progress display.
void Trainer::record(const std::string& stage, uint32_t epoch, uint32_t epochs, const Metrics& m) {
  add_row(stage, epoch, m);
  report(stage, epoch, epochs, m);
}

void Trainer::check_interrupt() const {
  if (opt_.interrupt && opt_.interrupt->load())
    throw Interrupted("interrupted: the last checkpoint in " + opt_.out_dir + " is intact; continue with --resume");
}

void Trainer::report(const std::string& stage, uint32_t epoch, uint32_t epochs, const Metrics& m) {
  if (!opt_.progress) return;
  Progress p;
  p.stage = stage;
  p.epoch = epoch;
  p.epochs = epochs;
  p.env_steps = s_->env_steps;
  const double now = now_seconds(), elapsed = now - started_;
  if (stage != shown_stage_) shown_stage_ = stage, stage_first_epoch_ = epoch > 0 ? epoch - 1 : 0, stage_started_ = last_report_;
  last_report_ = now;
  p.steps_per_second = elapsed > 0 ? s_->env_steps / elapsed : 0;
  const uint32_t done = epoch - stage_first_epoch_;
  // A decided skill's rows come at once, after its runs trained side by side: no ETA from them.
  p.eta_seconds = done > 0 && epochs > epoch && !recording_decided_ ? (now - stage_started_) / done * (epochs - epoch) : 0;
  p.metrics = m;
  opt_.progress(p);
}

void Trainer::add_row(const std::string& stage, uint32_t epoch, const Metrics& values) {
  std::string row = stage + "," + std::to_string(epoch) + "," + std::to_string(s_->env_steps) + "," + std::to_string(s_->episodes);
  for (size_t c = 4; c < columns_.size(); ++c) {
    auto it = values.find(columns_[c]);
    row += "," + (it == values.end() ? std::string() : fmt(it->second));
  }
  s_->rows.push_back(row);
  if (!writes()) return;
  std::string csv;
  for (size_t c = 0; c < columns_.size(); ++c) csv += (c ? "," : "") + columns_[c];
  csv += "\n";
  for (const auto& r : s_->rows) csv += r + "\n";
  write_file_atomic(opt_.out_dir + "/metrics.csv", csv);
}

// ------------------------------------------------------------------ checkpoints

// The state a stage would end in if it stopped now: the core's (critic, optimisers, PPO's RNG)
// and every component's, as a checkpoint holds them.
std::vector<uint8_t> Trainer::snapshot() {
  sdk::Writer w;
  w.put(s_->rng);
  save_components(w);
  return w.bytes;
}

void Trainer::restore(const std::vector<uint8_t>& snap) {
  sdk::Reader r(snap.data(), snap.size(), "the kept state");
  s_->rng = r.get<uint64_t>();
  load_components(r, "the kept state");
  h_->sync_replicas(true);
}

void Trainer::save_checkpoint() {
  sdk::Writer w;
  w.put(kStateMagic);
  w.put(kStateVersion);
  w.put_string(opt_.config.dump());
  s_->write(w);
  save_components(w);
  std::vector<uint8_t> file = seal_checkpoint(w.bytes);
  if (opt_.cluster && opt_.cluster->size() > 1) check_ranks_agree(file);
  if (writes()) write_file_atomic(opt_.out_dir + "/checkpoint.bin", file.data(), file.size());
}

// Every rank holds the same state at every checkpoint, or the run stops: ranks on machines
// whose CPUs pick other kernels, or with other plugins, would otherwise drift apart unseen.
void Trainer::check_ranks_agree(const std::vector<uint8_t>& file) {
  uint64_t hash = 1469598103934665603ull;  // FNV-1a
  for (uint8_t b : file) hash = (hash ^ b) * 1099511628211ull;
  sdk::Writer w;
  w.put(hash);
  const auto all = opt_.cluster->allgather(w.bytes);
  for (size_t r = 1; r < all.size(); ++r)
    if (all[r] != all[0])
      throw Error("rank " + std::to_string(r) + " of " + std::to_string(all.size()) + " holds another state than rank 0 at " +
                  name_of(s_->stage) + " epoch " + std::to_string(s_->epoch) +
                  " (other plugins, or a CPU that runs other kernels: HILORL_CPU=baseline on every rank)");
}

std::vector<Episode> Trainer::episodes(uint64_t base_seed, uint32_t count, VolleyMode mode) {
  const int n = opt_.cluster ? opt_.cluster->size() : 1;
  // Joint mode learns online: every rank runs all of its episodes alike.
  if (n == 1 || mode == VolleyMode::joint) return run_volley_episodes(*h_, base_seed, count, mode, volley_);
  // Rank r rolls out the episodes [count * r / n, count * (r + 1) / n) (each seeded by its
  // index, on the rank's threads); every rank then has all of them, in index order.
  const int r = opt_.cluster->rank();
  const uint32_t lo = static_cast<uint32_t>(uint64_t(count) * r / n), hi = static_cast<uint32_t>(uint64_t(count) * (r + 1) / n);
  sdk::Writer w;
  write_episodes(w, run_volley_episodes(*h_, base_seed + lo, hi - lo, mode, volley_));
  std::vector<Episode> all;
  const auto parts = opt_.cluster->allgather(w.bytes);
  for (size_t q = 0; q < parts.size(); ++q) {
    try {
      sdk::Reader rd(parts[q].data(), parts[q].size(), "rank " + std::to_string(q) + "'s episodes");
      for (Episode& e : read_episodes(rd)) all.push_back(std::move(e));
      rd.expect_end();
    } catch (const sdk::Error& e) {
      throw Error(e.what());
    }
  }
  if (all.size() != count) throw Error("the ranks rolled out " + std::to_string(all.size()) + " of " + std::to_string(count) + " episodes");
  return all;
}
void Trainer::save_components(sdk::Writer& w) {
  w.put<uint8_t>(flat_ ? 1 : 0);
  if (flat_) {
    w.put_vector(flat_->save(HLR_POLICY_SAVE_REPLAY));
  } else {
    h_->critic.save(w);
    h_->critic_opt.save(w);
    h_->planner_opt.save(w);
    w.put_vector(h_->master().planner->save());
  }
  w.put<uint32_t>(h_->option_count());
  // Pre-training on the workers: the options as a checkpoint holds them; planner training: the
  // options do not change, so they are saved once for all its checkpoints.
  if (!pool_state_.empty()) {
    for (const auto& blob : pool_state_) w.put_vector(blob);
    return;
  }
  for (auto& o : h_->master().options) w.put_vector(o->save(HLR_POLICY_SAVE_REPLAY));
}

void Trainer::load_checkpoint(const std::string& path) {
  std::vector<uint8_t> payload = open_checkpoint(read_file(path), path);
  try {
    sdk::Reader r(payload.data(), payload.size(), path);
    const uint32_t version = read_state_header(r);
    std::string saved_config = r.get_string();
    // The worker count does not change results (rollouts are seeded per episode), so it may differ.
    nlohmann::json a = complete_run_config(parse_config(saved_config, path + " (its config)"), path), b = opt_.config;
    a.erase("workers");
    b.erase("workers");
    if (a != b)
      throw Error(path + ": the checkpoint was written with a different config (" + first_difference(a, b) + "; see " +
                  opt_.out_dir + "/config.json)");
    // The run directory's config.json is what eval, automaton and report read: an edit to it
    // after the checkpoint would make them load the run under a config it was not trained with.
    const std::string stored = opt_.out_dir + "/config.json";
    if (fs::exists(stored)) {
      const std::vector<uint8_t> text = read_file(stored);
      nlohmann::json c;
      try {
        c = complete_run_config(nlohmann::json::parse(text.begin(), text.end()), stored);
      } catch (const nlohmann::json::exception& e) {
        throw Error(stored + ": " + e.what());
      }
      c.erase("workers");
      if (c != a)
        throw Error(stored + " was changed after the checkpoint was written (" + first_difference(a, c) +
                    "): restore it, or train into a new run directory");
    }
    State s = State::read(r, version);
    load_components(r, path);
    *s_ = std::move(s);
  } catch (const sdk::Error& e) {
    throw Error(e.what());
  }
  h_->sync_replicas(true);
}

void Trainer::load_components(sdk::Reader& r, const std::string& path) {
  bool flat = r.get<uint8_t>() != 0;
  if (flat != static_cast<bool>(flat_)) throw Error(path + ": checkpoint is " + (flat ? "" : "not ") + "a flat-baseline run");
  if (flat) {
    flat_->load(r.get_vector<uint8_t>());
  } else {
    h_->critic.load(r, "critic");
    h_->critic_opt.load(r, "critic optimiser");
    h_->planner_opt.load(r, "planner optimiser");
    h_->master().planner->load(r.get_vector<uint8_t>());
  }
  uint32_t n = r.get<uint32_t>();
  if (flat) {
    // Flat runs written by older builds also saved the (unused) options of a hierarchy.
    for (uint32_t k = 0; k < n; ++k) r.get_vector<uint8_t>();
    n = 0;
  }
  if (n != h_->option_count())
    throw Error(path + ": checkpoint has " + std::to_string(n) + " options, the environment has " + std::to_string(h_->option_count()));
  for (auto& o : h_->master().options) o->load(r.get_vector<uint8_t>());
  r.expect_end();
}

// Fine-tuning starts from another run's trained planner, critic and options under this run's
// config (typically a changed environment); the components reject blobs that do not fit.
void Trainer::load_from_run(const std::string& run_dir) {
  const std::string path = run_dir + "/checkpoint.bin";
  std::vector<uint8_t> payload = open_checkpoint(read_file(path), path);
  try {
    sdk::Reader r(payload.data(), payload.size(), path);
    const uint32_t version = read_state_header(r);
    r.get_string();  // its config: this run's replaces it
    const State s = State::read(r, version);
    if (s.stage != Stage::done)
      throw Error(path + ": the run has not finished (stage '" + name_of(s.stage) + "'); fine-tune from a trained run");
    load_components(r, path);
  } catch (const sdk::Error& e) {
    throw Error(e.what());
  }
  h_->sync_replicas(true);
}

Trainer::CheckpointHeader Trainer::read_checkpoint_header(const std::vector<uint8_t>& payload, const std::string& path) {
  try {
    sdk::Reader r(payload.data(), payload.size(), path);
    CheckpointHeader h;
    h.version = read_state_header(r);
    h.config = r.get_string();
    h.stage = name_of(State::read(r, h.version).stage);
    h.flat = r.get<uint8_t>() != 0;
    return h;
  } catch (const sdk::Error& e) {
    throw Error(e.what());
  }
}

std::unique_ptr<Trainer> Trainer::open_run(const Registry& registry, const std::string& run_dir, int workers) {
  TrainOptions o;
  o.config = complete_run_config(read_config_json(run_dir + "/config.json"), run_dir + "/config.json");
  // Load without re-running anything; the stored config must match the checkpoint's, so the
  // worker count is applied after the load.
  o.out_dir = run_dir;
  o.resume = true;
  const std::string ck = run_dir + "/checkpoint.bin";
  o.flat = read_checkpoint_header(open_checkpoint(read_file(ck), ck), ck).flat;
  if (workers > 0) o.config["workers"] = workers;
  return std::make_unique<Trainer>(registry, o);
}

}  // namespace hilorl
