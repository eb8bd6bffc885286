#include "hilorl/core/trainer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "hilorl/core/checkpoint.hpp"
#include "hilorl/core/ppo.hpp"
#include "hilorl/core/run_config.hpp"
#include "hilorl/core/seed_streams.hpp"
#include "hilorl/core/volley.hpp"
#include "hilorl/cpp/config.hpp"
#include "hilorl/cpp/serial.hpp"

namespace fs = std::filesystem;

namespace hilorl {

MetricStat mean_interval(const std::vector<double>& xs, double quantile) {
  MetricStat s;
  if (xs.empty()) return s;
  const double n = static_cast<double>(xs.size());
  double sum = 0, var = 0;
  for (double x : xs) sum += x;
  s.mean = sum / n;
  for (double x : xs) var += (x - s.mean) * (x - s.mean);
  const double half = n > 1 ? quantile * std::sqrt(var / (n - 1) / n) : 0.0;
  s.low = s.mean - half;
  s.high = s.mean + half;
  return s;
}

namespace {

double now_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

// Mean and a 95 % interval: Wilson's for rates (values all 0 or 1), normal otherwise.
MetricStat summarise(const std::vector<double>& xs) {
  const double z = 1.959963984540054, n = static_cast<double>(xs.size());
  bool binary = !xs.empty();
  for (double x : xs) binary = binary && (x == 0.0 || x == 1.0);
  if (!binary) return mean_interval(xs, z);
  MetricStat s;
  double sum = 0;
  for (double x : xs) sum += x;
  s.mean = sum / n;
  const double centre = (s.mean + z * z / (2 * n)) / (1 + z * z / n);
  const double half = z * std::sqrt(s.mean * (1 - s.mean) / n + z * z / (4 * n * n)) / (1 + z * z / n);
  s.low = centre - half;
  s.high = centre + half;
  return s;
}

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

}  // namespace

nlohmann::json EvalReport::to_json() const {
  nlohmann::json m = nlohmann::json::object();
  for (const auto& [k, v] : metrics) m[k] = v.to_json();
  return {{"episodes", episodes},        {"mean_return", ret.to_json()}, {"mean_length", length.to_json()},
          {"metrics", m},                {"option_share", option_share},   {"terminated_in", terminated_in},
          {"seconds", seconds},          {"steps_per_second", steps_per_second}};
}

namespace {

// A run's stages. pretrained: the pool is trained and the run stopped there (pretrain only);
// finetune: the components came from another run (--from) and are evaluated before the joint
// stage fine-tunes them; flat: the flat baseline's only stage. A checkpoint stores the name.
enum class Stage { pretrain, pretrained, finetune, planner, joint, flat, done };
constexpr std::pair<Stage, const char*> kStageNames[] = {
    {Stage::pretrain, "pretrain"}, {Stage::pretrained, "pretrained"}, {Stage::finetune, "finetune"}, {Stage::planner, "planner"},
    {Stage::joint, "joint"},       {Stage::flat, "flat"},             {Stage::done, "done"}};

const char* name_of(Stage stage) {
  for (const auto& [s, name] : kStageNames)
    if (s == stage) return name;
  return "unknown";
}

Stage read_stage(sdk::Reader& r) {
  const std::string name = r.get_string();
  for (const auto& [s, n] : kStageNames)
    if (name == n) return s;
  r.fail("unknown stage '" + sdk::excerpt(name) + "'");
}

}  // namespace

// Everything the core needs to continue a run bit-for-bit (components keep their own state).
struct Trainer::State {
  Stage stage = Stage::pretrain;
  uint32_t epoch = 0;              // within the stage
  uint32_t skill = 0;              // pretrain: the skill being learned
  uint64_t skill_steps = 0;        // pretrain: steps on that skill
  uint64_t env_steps = 0, episodes = 0;
  uint64_t rng = 0;
  std::vector<std::string> rows;   // the metrics CSV, without its header
  // The stage's best evaluation so far and what scored it (empty: nothing kept yet):
  // pretrain.keep_best keeps the skill's policy, model selection a snapshot().
  double best_score = 0;
  double best_shortfall = 0;  // model selection: how far the kept validation is outside select's bounds
  uint32_t best_epoch = 0;
  std::vector<uint8_t> best;
  std::vector<uint8_t> restart_from;  // select.restarts > 1: the stage's start (a snapshot())

  // The one rule of every stage's selection: a candidate (scored at `epoch`, `shortfall` outside
  // select's bounds, 0 where there are none) is kept, as `save()` makes it, when nothing is kept
  // yet or it beats the kept one: a smaller shortfall, else a score at least as high (the later of
  // equals, which has trained more).
  template <class Save>
  void offer(double score, double shortfall, uint32_t epoch, Save&& save) {
    if (best.empty() || shortfall < best_shortfall || (shortfall == best_shortfall && score >= best_score))
      best_score = score, best_shortfall = shortfall, best_epoch = epoch, best = save();
  }
  void forget_best() { best_score = 0, best_shortfall = 0, best_epoch = 0, best.clear(); }
};

Trainer::State Trainer::read_state(sdk::Reader& r, uint32_t version) {
  State s;
  s.stage = read_stage(r);
  s.epoch = r.get<uint32_t>();
  s.skill = r.get<uint32_t>();
  s.skill_steps = r.get<uint64_t>();
  s.env_steps = r.get<uint64_t>();
  s.episodes = r.get<uint64_t>();
  s.rng = r.get<uint64_t>();
  uint64_t rows = r.get<uint64_t>();
  for (uint64_t i = 0; i < rows; ++i) s.rows.push_back(r.get_string());
  if (version >= 2) {
    s.best_score = r.get<double>();
    s.best_epoch = r.get<uint32_t>();
    s.best = r.get_vector<uint8_t>();
  }
  if (version >= 3) s.restart_from = r.get_vector<uint8_t>();
  if (version >= 4) s.best_shortfall = r.get<double>();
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
    write_file_atomic(opt_.out_dir + "/config.json", cfg.dump(2) + "\n");
    if (!opt_.from_run.empty()) {
      if (opt_.flat) throw Error("--from: fine-tuning needs a hierarchical run, not --flat");
      load_from_run(opt_.from_run);
      s_->stage = Stage::finetune;
    } else if (!opt_.pool_dir.empty() && !opt_.flat) {
      load_pool(opt_.pool_dir);
      s_->stage = Stage::planner;
    }
  }
  check_pretrain();
  if (!opt_.flat) read_handover();
  if (!opt_.flat)
    for (const char* stage : {"planner_training", "joint"}) check_selection(stage);
  started_ = stage_started_ = last_report_ = now_seconds();
}

// A validation's value of a quantity select can name: "return", "length", "success" (the
// environment's success metric) or any of the environment's metrics.
double Trainer::validation_value(const EvalReport& v, const std::string& name) const {
  if (name == "return") return v.ret.mean;
  if (name == "length") return v.length.mean;
  return v.metrics.at(name == "success" ? h_->metric_names()[h_->success_metric()] : name).mean;
}

void Trainer::check_pretrain() const {
  const auto& pc = opt_.config["pretrain"];
  // Ranges are checked with the config (run_config.cpp); these are the keys that depend on others.
  const uint32_t restarts = pc["restarts"];
  if (restarts > 1 && pc["keep_best"].get<bool>())
    throw Error("config keys 'pretrain.restarts' and 'pretrain.keep_best' exclude each other: a skill keeps its best run "
                "or its best evaluation, not both");
  if (restarts > 1 && pc["restart_episodes"].get<uint32_t>() == 0)
    throw Error("config key 'pretrain.restart_episodes' must be at least 1: the best run is chosen on them");
}

// pretrain.handover names skills: {"reach": ["approach", "grab"]} starts a share of reach's
// episodes where the learned approach and grab, run in that order, hand over. Each predecessor
// pre-trains before the skill (skills pre-train in the environment's order).
void Trainer::read_handover() {
  const auto& names = h_->option_names();
  handover_.assign(names.size(), {});
  handover_share_ = opt_.config["pretrain"]["handover_share"];
  const auto index = [&](const std::string& name, const std::string& where) {
    const auto it = std::find(names.begin(), names.end(), name);
    if (it == names.end()) {
      std::string known;
      for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
      throw Error("config key '" + where + "': no skill '" + name + "' (the skills: " + known + ")");
    }
    return static_cast<uint32_t>(it - names.begin());
  };
  for (const auto& [skill, chain] : opt_.config["pretrain"]["handover"].items()) {
    const std::string where = "pretrain.handover." + skill;
    const uint32_t k = index(skill, "pretrain.handover");
    if (!chain.is_array() || chain.empty())
      throw Error("config key '" + where + "': expected a non-empty list of skill names, got " + sdk::excerpt_value(chain));
    for (const auto& p : chain) {
      if (!p.is_string()) throw Error("config key '" + where + "': expected skill names, got " + sdk::excerpt_value(p));
      const uint32_t j = index(p.get<std::string>(), where);
      if (j >= k)
        throw Error("config key '" + where + "': '" + p.get<std::string>() + "' pre-trains after '" + skill +
                    "', so it cannot hand over to it");
      handover_[k].push_back(j);
    }
  }
}

// Up front, so that a typo does not surface only after pre-training.
void Trainer::check_selection(const std::string& stage) const {
  const auto& sel = opt_.config[stage]["select"];
  const std::string key = stage + ".select", by = sel["by"];
  const uint32_t restarts = sel["restarts"];
  if (restarts > 1 && sel["episodes"].get<uint32_t>() == 0)
    throw Error("config key '" + key + ".restarts' is " + std::to_string(restarts) + ", but '" + key +
                ".episodes' is 0: the best run is chosen by validation");
  const auto& names = h_->metric_names();
  const bool named_success = std::find(names.begin(), names.end(), "success") != names.end();
  std::string known = "\"return\", \"length\"";
  if (h_->success_metric() >= 0 && !named_success) known += ", \"success\"";  // else listed as a metric
  for (const auto& n : names) known += ", \"" + n + "\"";
  const auto check_name = [&](const std::string& where, const std::string& name) {
    const bool ok = name == "return" || name == "length" || (name == "success" && h_->success_metric() >= 0) ||
                    std::find(names.begin(), names.end(), name) != names.end();
    if (!ok)
      throw Error("config key '" + where + "' names \"" + name + "\", which " + opt_.config["env"]["id"].get<std::string>() +
                  " does not measure (one of " + known + ")");
  };
  check_name(key + ".by", by);
  for (const char* side : {"at_most", "at_least"})
    for (const auto& [name, bound] : sel[side].items()) {
      check_name(key + "." + side, name);
      if (!bound.is_number())
        throw Error("config key '" + key + "." + side + "." + name + "' must be a number, got " + bound.dump());
    }
}

Trainer::~Trainer() = default;

void Trainer::check_interrupt() const {
  if (opt_.interrupt && opt_.interrupt->load())
    throw Interrupted("interrupted: the last checkpoint in " + opt_.out_dir + " is intact; continue with --resume");
}

void Trainer::report(const std::string& stage, uint32_t epoch, uint32_t epochs, const std::map<std::string, double>& m) {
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
  p.eta_seconds = done > 0 && epochs > epoch ? (now - stage_started_) / done * (epochs - epoch) : 0;
  p.metrics = m;
  opt_.progress(p);
}

void Trainer::add_row(const std::string& stage, uint32_t epoch, const std::map<std::string, double>& values) {
  std::string row = stage + "," + std::to_string(epoch) + "," + std::to_string(s_->env_steps) + "," + std::to_string(s_->episodes);
  for (size_t c = 4; c < columns_.size(); ++c) {
    auto it = values.find(columns_[c]);
    row += "," + (it == values.end() ? std::string() : fmt(it->second));
  }
  s_->rows.push_back(row);
  std::string csv;
  for (size_t c = 0; c < columns_.size(); ++c) csv += (c ? "," : "") + columns_[c];
  csv += "\n";
  for (const auto& r : s_->rows) csv += r + "\n";
  write_file_atomic(opt_.out_dir + "/metrics.csv", csv);
}

// ------------------------------------------------------------------ stage 1: skills

// A skill episode starts from the skill's own start states (skill_reset) or, for a share
// pretrain.handover_share of them (drawn per episode seed), where the learned options of its
// pretrain.handover predecessors leave the task's episode: from the task's start, each acting
// until its done. A chain that fails starts from the skill's own states. Returns the
// environment steps the predecessors took.
uint64_t Trainer::start_skill_episode(uint32_t skill, uint64_t seed, std::vector<double>& obs) {
  Worker& w = h_->master();
  uint64_t steps = 0;
  if (!handover_[skill].empty() && Rng{seed ^ stream::kHandoverDrawSalt}.uniform() < handover_share_) {
    w.env->reset(seed, obs.data());
    bool handed = true;
    for (uint32_t p : handover_[skill]) {
      const OptionRun run = run_option(*w.env, *w.options[p], p, obs);
      steps += run.steps;
      if (!run.done || run.ended) {
        handed = false;
        break;
      }
    }
    if (handed) return steps;
  }
  w.env->skill_reset(skill, seed, obs.data());
  return steps;
}

double Trainer::skill_success(uint32_t skill, uint32_t episodes, uint64_t seeds) {
  Worker& w = h_->master();
  const auto& pc = opt_.config["pretrain"];
  const uint32_t max_steps = pc["episode_steps"];
  std::vector<double> obs(h_->obs_dim()), next(h_->obs_dim()), act(h_->act_dim());
  uint32_t ok = 0;
  for (uint32_t e = 0; e < episodes; ++e) {
    start_skill_episode(skill, Rng::derive(opt_.config["seed"], seeds) + e, obs);
    for (uint32_t t = 0; t < max_steps; ++t) {
      w.options[skill]->act(1, obs.data(), false, act.data());
      hlr_step_result r = w.env->step(act.data(), next.data());
      double reward;
      uint32_t done = 0;
      w.env->skill_status(skill, &reward, &done);
      if (done) {
        ++ok;
        break;
      }
      if (r.terminated || r.truncated) break;
      std::swap(obs, next);
    }
  }
  return episodes ? static_cast<double>(ok) / episodes : 0.0;
}

void Trainer::pretrain() {
  const auto& pc = opt_.config["pretrain"];
  const uint64_t budget = pc["steps"], eval_every = pc["eval_every"];
  const uint32_t max_steps = pc["episode_steps"], eval_eps = pc["eval_episodes"], ups = pc["updates_per_step"];
  const double target = pc["success"];
  const uint32_t confirm_eps = pc["confirm_episodes"];
  const bool keep_best = pc["keep_best"];
  // A skill that misses its success target within the budget is trained again from its start,
  // up to pretrain.restarts runs (each on its own episodes: skill_steps runs on across them), and
  // keeps the run whose option, acting alone on the environment's own episodes, has the best
  // mean return. (check_pretrain has vetted the keys.)
  const uint32_t restarts = pc["restarts"], restart_eps = pc["restart_episodes"];
  Worker& w = h_->master();
  std::vector<double> obs(h_->obs_dim()), next(h_->obs_dim()), act(h_->act_dim());
  const uint64_t seed = opt_.config["seed"];
  for (; s_->skill < h_->option_count(); ++s_->skill, s_->skill_steps = 0, s_->epoch = 0) {
    const uint32_t k = s_->skill;
    Policy& pol = *w.options[k];
    const std::string& name = h_->option_names()[k];
    const std::string stage = "pretrain/" + name;
    const uint32_t chunks = static_cast<uint32_t>((budget + eval_every - 1) / eval_every);
    if (restarts > 1 && s_->skill_steps == 0) s_->restart_from = pol.save(HLR_POLICY_SAVE_REPLAY);
    bool reached = false;
    while (s_->skill_steps < budget * restarts && !reached) {
      // One chunk of eval_every steps, then evaluate, log and checkpoint.
      const uint64_t run = s_->skill_steps / budget, run_end = (run + 1) * budget;
      const uint64_t chunk_end = std::min<uint64_t>(run_end, s_->skill_steps + eval_every);
      double critic_loss = 0;
      uint32_t n_upd = 0;
      while (s_->skill_steps < chunk_end) {
        check_interrupt();
        s_->env_steps += start_skill_episode(k, Rng::derive(seed, stream::kSkillEpisodes + k) + s_->episodes, obs);
        pol.episode_start();
        ++s_->episodes;
        for (uint32_t t = 0; t < max_steps && s_->skill_steps < chunk_end; ++t) {
          pol.act(1, obs.data(), true, act.data());
          hlr_step_result r = w.env->step(act.data(), next.data());
          double reward;
          uint32_t done = 0;
          w.env->skill_status(k, &reward, &done);
          pol.observe(obs.data(), act.data(), reward, next.data(), done || r.terminated);
          hlr_policy_stats st = pol.update(ups);
          if (st.updates) critic_loss += st.critic_loss, ++n_upd;
          ++s_->skill_steps;
          ++s_->env_steps;
          if (done || r.terminated || r.truncated) break;
          std::swap(obs, next);
        }
      }
      double success = skill_success(k, eval_eps);
      std::map<std::string, double> m{{"skill_success", success}};
      reached = success >= target;
      if (reached && confirm_eps) {
        // An evaluation that reaches the target may be a lucky one on its few episodes: the
        // skill stops only if it holds on fresh ones too, and is scored by those.
        success = skill_success(k, confirm_eps, stream::kSkillConfirmation);
        m["confirm_success"] = success;
        reached = success >= target;
      }
      ++s_->epoch;
      const auto kept_policy = [&] { return pol.save(HLR_POLICY_SAVE_REPLAY); };
      if (keep_best && !reached) s_->offer(success, 0, s_->epoch, kept_policy);
      if (n_upd) m["critic_loss"] = critic_loss / n_upd;
      const bool run_ends = !reached && s_->skill_steps == run_end;
      if (restarts > 1 && run_ends) {
        const double score = evaluate_option(k, restart_eps).ret.mean;
        m["alone_return"] = score;
        s_->offer(score, 0, static_cast<uint32_t>(run + 1), kept_policy);
        if (run + 1 < restarts) pol.load(s_->restart_from);
      }
      add_row(stage, s_->epoch, m);
      report(stage, s_->epoch, chunks * restarts, m);
      if (reached || s_->skill_steps >= budget * restarts) break;
      save_checkpoint();
    }
    if (!reached && opt_.progress)
      std::fprintf(stderr, "note: skill '%s' did not reach success %.2f within %llu steps%s\n", name.c_str(), target,
                   static_cast<unsigned long long>(budget), restarts > 1 ? " in any run" : "");
    // Not reached: the pool gets the policy that evaluated best (keep_best), or the best run
    // (restarts), when that is not the last one. Reached: the policy that reached it.
    const uint32_t last = restarts > 1 ? restarts : s_->epoch;
    if (!reached && !s_->best.empty() && s_->best_epoch != last) {
      pol.load(s_->best);
      if (opt_.progress)
        std::fprintf(stderr, "note: skill '%s' keeps its %s %u of %u (%s %.3f)\n", name.c_str(),
                     restarts > 1 ? "run" : "evaluation", s_->best_epoch, last, restarts > 1 ? "alone return" : "success",
                     s_->best_score);
    }
    s_->forget_best();
    s_->restart_from.clear();
    if (s_->skill + 1 < h_->option_count()) {
      // Save with the next skill as the resume point.
      ++s_->skill;
      s_->skill_steps = 0;
      s_->epoch = 0;
      save_checkpoint();
      --s_->skill;
    }
  }
  h_->sync_replicas(true);
  write_pool();
}

void Trainer::write_pool() {
  const std::string dir = opt_.out_dir + "/pretrained";
  nlohmann::json pool = {{"policy", opt_.config["policy"]}, {"options", nlohmann::json::array()}};
  for (uint32_t k = 0; k < h_->option_count(); ++k) {
    std::string file = std::to_string(k) + "_" + h_->option_names()[k] + ".bin";
    // With the replay buffer: a run that loads the pool continues exactly as this one does.
    std::vector<uint8_t> blob = seal_checkpoint(h_->master().options[k]->save(HLR_POLICY_SAVE_REPLAY));
    write_file_atomic(dir + "/" + file, blob.data(), blob.size());
    const OptionPolicy op = option_policy(opt_.config, h_->option_names(), k);
    pool["options"].push_back({{"skill", h_->option_names()[k]}, {"file", file}, {"policy", {{"id", op.id}, {"config", op.config}}}});
  }
  write_file_atomic(dir + "/pool.json", pool.dump(2) + "\n");
}

void Trainer::load_pool(const std::string& dir) {
  nlohmann::json pool;
  try {
    std::vector<uint8_t> text = read_file(dir + "/pool.json");
    pool = nlohmann::json::parse(text.begin(), text.end());
  } catch (const nlohmann::json::exception& e) {
    throw Error(dir + "/pool.json: " + e.what());
  }
  for (uint32_t k = 0; k < h_->option_count(); ++k) {
    const std::string& name = h_->option_names()[k];
    const nlohmann::json* entry = nullptr;
    for (const auto& o : pool["options"])
      if (o["skill"] == name) entry = &o;
    if (!entry) throw Error(dir + "/pool.json has no option for skill '" + name + "'");
    std::string path = dir + "/" + (*entry)["file"].get<std::string>();
    h_->master().options[k]->load(open_checkpoint(read_file(path), path));
  }
  h_->sync_replicas(true);
}

// ------------------------------------------------------------------ stages 2 and 3: the planner

void Trainer::train_planner(bool joint) {
  const auto& cfg = opt_.config;
  const auto& sc = joint ? cfg["joint"] : cfg["planner_training"];
  // With select.restarts R > 1 the stage runs R times from its start state (R x epochs epochs,
  // numbered on), each on its own episodes, and selection keeps the best validation of all.
  const uint32_t per_run = sc["epochs"], episodes = sc["episodes"], restarts = sc["select"]["restarts"];
  const uint32_t epochs = per_run * restarts;
  const PpoParams ppo = PpoParams::from(cfg["ppo"]);
  const VolleyParams vp = VolleyParams::from(cfg);
  // Frozen (joint.train_planner false): only the options learn, as when fine-tuning them to a
  // changed environment under a trained planner (the paper's section 4.5).
  const bool update_planner = !joint || sc["train_planner"].get<bool>();
  const double threshold = cfg["ppo"]["success_threshold"];
  const std::string stage = joint ? "joint" : "planner";
  if (joint && s_->epoch == 0 && sc["reset_replay"].get<bool>()) {
    // The options' reward changes here (the skill's, then Eq. 4's surrogate): optionally their
    // replay buffers start empty rather than mixing the two.
    for (auto& o : h_->master().options) o->load(o->save(0));
    h_->sync_replicas(true);
  }
  if (restarts > 1 && s_->epoch == 0) s_->restart_from = snapshot();
  const int sm = h_->success_metric();
  // Model selection: every select.every epochs the components are evaluated on select.episodes
  // validation episodes (seeded apart from the evaluation's, the same ones each time) and the
  // stage ends with those that scored best rather than the last.
  // (check_selection has vetted the keys.)
  const uint32_t select_eps = sc["select"]["episodes"], select_every = sc["select"]["every"];
  const std::string select_by = sc["select"]["by"];
  for (; s_->epoch < epochs; ++s_->epoch) {
    check_interrupt();
    const uint32_t restart = s_->epoch / per_run, within = s_->epoch % per_run;
    if (restart > 0 && within == 0) {
      restore(s_->restart_from);
      s_->rng = Rng::derive(s_->rng, restart);
    }
    uint64_t base = Rng::derive(cfg["seed"], joint ? stream::kJointEpisodes : stream::kPlannerEpisodes);
    if (restart > 0) base = Rng::derive(base, restart);
    base += uint64_t(within) * episodes;
    std::vector<Episode> eps =
        run_volley_episodes(*h_, base, episodes, joint ? VolleyMode::joint : VolleyMode::collect, vp);
    check_interrupt();
    PpoStats st;
    if (update_planner) {
      Rng rng(s_->rng);
      st = ppo_update(*h_, eps, ppo, rng);
      s_->rng = rng.state();
    }
    std::map<std::string, double> m;
    std::vector<uint32_t> option_steps(h_->option_count(), 0);
    double ret = 0, len = 0, succ = 0;
    std::vector<double> msum(h_->metric_names().size(), 0.0);
    for (const auto& e : eps) {
      ret += e.ret;
      len += e.length;
      s_->env_steps += e.length;
      for (size_t i = 0; i < msum.size(); ++i) msum[i] += e.metrics[i];
      for (size_t k = 0; k < option_steps.size(); ++k) option_steps[k] += e.option_steps[k];
      if (sm >= 0) succ += e.metrics[sm];
    }
    s_->episodes += eps.size();
    if (joint) {
      double cl = 0;
      uint32_t nu = 0;
      for (uint32_t k = 0; k < h_->option_count(); ++k) {
        uint32_t n = option_steps[k] * sc["updates_per_step"].get<uint32_t>();
        if (!n) continue;
        hlr_policy_stats ps = h_->master().options[k]->update(n);
        if (ps.updates) cl += ps.critic_loss, ++nu;
      }
      if (nu) m["critic_loss"] = cl / nu;
    }
    const double n = std::max<size_t>(eps.size(), 1);
    m["mean_return"] = ret / n;
    m["mean_length"] = len / n;
    m["success"] = succ / n;
    for (size_t i = 0; i < msum.size(); ++i) m["m_" + h_->metric_names()[i]] = msum[i] / n;
    m["policy_loss"] = st.policy_loss;
    m["value_loss"] = st.value_loss;
    m["entropy"] = st.entropy;
    m["approx_kl"] = st.approx_kl;
    if (update_planner) {
      hlr_planner_schedule sched = h_->master().planner->schedule(HLR_SCHEDULE_EPOCH, succ / n >= threshold);
      m["temperature"] = sched.temperature;
    }
    h_->sync_replicas(joint);
    if (select_eps && ((within + 1) % select_every == 0 || within + 1 == per_run)) {
      const EvalReport v = evaluate_on(Rng::derive(cfg["seed"], stream::kValidation), select_eps);
      m["val_return"] = v.ret.mean;
      if (sm >= 0) m["val_success"] = v.metrics.at(h_->metric_names()[sm]).mean;
      for (const auto& [name, stat] : v.metrics) m["val_m_" + name] = stat.mean;
      // Within the bounds beats outside them; then the smaller shortfall, then the higher score,
      // then the later of equals (more trained).
      double shortfall = 0;
      for (const auto& [name, bound] : sc["select"]["at_most"].items())
        shortfall += std::max(0.0, validation_value(v, name) - bound.get<double>());
      for (const auto& [name, bound] : sc["select"]["at_least"].items())
        shortfall += std::max(0.0, bound.get<double>() - validation_value(v, name));
      const double score = validation_value(v, select_by);
      s_->offer(score, shortfall, s_->epoch + 1, [&] { return snapshot(); });
    }
    add_row(stage, s_->epoch + 1, m);
    report(stage, s_->epoch + 1, epochs, m);
    if (s_->epoch + 1 < epochs) {
      ++s_->epoch;
      save_checkpoint();
      --s_->epoch;
    }
  }
  if (!s_->best.empty()) {
    if (s_->best_epoch != epochs) {
      restore(s_->best);
      if (opt_.progress)
        std::fprintf(stderr, "note: %s keeps epoch %u of %u (validation %s %.3f%s)\n", stage.c_str(), s_->best_epoch, epochs,
                     select_by.c_str(), s_->best_score, s_->best_shortfall > 0 ? ", the closest to its bounds" : "");
    }
    s_->forget_best();
  }
  s_->restart_from.clear();
}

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

// ------------------------------------------------------------------ the flat baseline

void Trainer::train_flat() {
  const auto& fc = opt_.config["flat"];
  const uint64_t budget = fc["steps"], eval_every = fc["eval_every"];
  const uint32_t ups = fc["updates_per_step"];
  Worker& w = h_->master();
  std::vector<double> obs(h_->obs_dim()), next(h_->obs_dim()), act(h_->act_dim());
  const uint32_t chunks = static_cast<uint32_t>((budget + eval_every - 1) / eval_every);
  while (s_->env_steps < budget) {
    const uint64_t chunk_end = std::min<uint64_t>(budget, s_->env_steps + eval_every);
    while (s_->env_steps < chunk_end) {
      check_interrupt();
      w.env->reset(Rng::derive(opt_.config["seed"], stream::kFlatEpisodes) + s_->episodes, obs.data());
      flat_->episode_start();
      ++s_->episodes;
      for (;;) {
        flat_->act(1, obs.data(), true, act.data());
        hlr_step_result r = w.env->step(act.data(), next.data());
        flat_->observe(obs.data(), act.data(), r.reward, next.data(), r.terminated);
        flat_->update(ups);
        ++s_->env_steps;
        if (r.terminated || r.truncated) break;
        std::swap(obs, next);
      }
    }
    EvalReport e = evaluate(opt_.config["pretrain"]["eval_episodes"]);
    std::map<std::string, double> m{{"mean_return", e.ret.mean}, {"mean_length", e.length.mean}};
    for (const auto& [k, v] : e.metrics) m["m_" + k] = v.mean;
    if (h_->success_metric() >= 0) m["success"] = e.metrics[h_->metric_names()[h_->success_metric()]].mean;
    ++s_->epoch;
    add_row("flat", s_->epoch, m);
    report("flat", s_->epoch, chunks, m);
    if (s_->env_steps < budget) save_checkpoint();
  }
}

// One policy acting on the environment's own episodes, every step: the flat baseline, or an
// option on its own (pretrain.restarts).
EvalReport Trainer::evaluate_alone(Policy& policy, const std::string& name, uint64_t first_seed, uint32_t episodes) {
  require_at_least(episodes, 1, "evaluation episodes");
  Worker& w = h_->master();
  std::vector<double> obs(h_->obs_dim()), act(h_->act_dim()), m(h_->metric_names().size());
  std::vector<double> rets, lens;
  std::vector<std::vector<double>> per(m.size());
  double t0 = now_seconds();
  uint64_t steps = 0, ended = 0;
  for (uint32_t e = 0; e < episodes; ++e) {
    w.env->reset(first_seed + e, obs.data());
    double ret = 0;
    uint32_t len = 0;
    for (;;) {
      policy.act(1, obs.data(), false, act.data());
      hlr_step_result r = w.env->step(act.data(), obs.data());
      ret += r.reward;
      ++len;
      ended += r.terminated != 0;
      if (r.terminated || r.truncated) break;
    }
    w.env->metrics(m.data());
    for (size_t i = 0; i < m.size(); ++i) per[i].push_back(m[i]);
    rets.push_back(ret);
    lens.push_back(len);
    steps += len;
  }
  EvalReport rep;
  rep.episodes = episodes;
  rep.ret = summarise(rets);
  rep.length = summarise(lens);
  for (size_t i = 0; i < m.size(); ++i) rep.metrics[h_->metric_names()[i]] = summarise(per[i]);
  rep.seconds = now_seconds() - t0;
  rep.steps_per_second = rep.seconds > 0 ? steps / rep.seconds : 0;
  rep.option_share[name] = 1.0;
  rep.terminated_in[name] = episodes ? static_cast<double>(ended) / episodes : 0.0;
  return rep;
}

// ------------------------------------------------------------------ evaluation

EvalReport Trainer::evaluate_option(uint32_t skill, uint32_t episodes) {
  return evaluate_alone(*h_->master().options.at(skill), h_->option_names().at(skill),
                        Rng::derive(opt_.config["seed"], stream::kAlone), episodes);
}

uint64_t Trainer::evaluation_seed() const { return Rng::derive(opt_.config["seed"], stream::kEvaluation); }

EvalReport Trainer::evaluate(uint32_t episodes, std::vector<Episode>* kept) {
  if (flat_) {
    if (kept) throw Error("a flat run has no decisions to keep");
    return evaluate_alone(*flat_, "flat", evaluation_seed(), episodes);
  }
  return evaluate_on(evaluation_seed(), episodes, kept);
}

EvalReport Trainer::evaluate_on(uint64_t first_seed, uint32_t episodes, std::vector<Episode>* kept) {
  require_at_least(episodes, 1, "evaluation episodes");
  const VolleyParams vp = VolleyParams::from(opt_.config);
  double t0 = now_seconds();
  std::vector<Episode> eps = run_volley_episodes(*h_, first_seed, episodes, VolleyMode::evaluate, vp);
  EvalReport rep = episodes_report(*h_, eps);
  rep.seconds = now_seconds() - t0;
  rep.steps_per_second = rep.seconds > 0 ? rep.steps / rep.seconds : 0;
  if (kept) *kept = std::move(eps);
  return rep;
}

EvalReport episodes_report(const Hierarchy& h, const std::vector<Episode>& eps) {
  EvalReport rep;
  rep.episodes = static_cast<uint32_t>(eps.size());
  std::vector<double> rets, lens;
  std::vector<std::vector<double>> per(h.metric_names().size());
  std::vector<double> share(h.option_count(), 0.0), ended(h.option_count(), 0.0);
  for (const auto& e : eps) {
    rets.push_back(e.ret);
    lens.push_back(e.length);
    rep.steps += e.length;
    for (size_t i = 0; i < per.size(); ++i) per[i].push_back(e.metrics[i]);
    for (size_t k = 0; k < share.size(); ++k) share[k] += e.option_steps[k];
    if (e.terminated && !e.volleys.empty()) ended[e.volleys.back().option] += 1;
  }
  rep.ret = summarise(rets);
  rep.length = summarise(lens);
  for (size_t i = 0; i < per.size(); ++i) rep.metrics[h.metric_names()[i]] = summarise(per[i]);
  for (size_t k = 0; k < share.size(); ++k) {
    rep.option_share[h.option_names()[k]] = rep.steps ? share[k] / rep.steps : 0.0;
    rep.terminated_in[h.option_names()[k]] = eps.empty() ? 0.0 : ended[k] / eps.size();
  }
  return rep;
}

EvalReport Trainer::run() {
  if (opt_.flat) {
    if (s_->stage == Stage::flat) train_flat();
  } else {
    if (s_->stage == Stage::pretrain) {
      if (s_->skill == 0 && s_->skill_steps == 0 && s_->epoch == 0) save_checkpoint();
      pretrain();
      s_->stage = opt_.pretrain_only ? Stage::pretrained : Stage::planner;
      s_->epoch = 0;
      save_checkpoint();
    }
    if (opt_.pretrain_only) return EvalReport{};
    if (s_->stage == Stage::pretrained) s_->stage = Stage::planner;
    if (s_->stage == Stage::finetune) {
      // The transferred components, before any fine-tuning (Table 5's "before").
      EvalReport before = evaluate(opt_.config["eval"]["episodes"]);
      write_file_atomic(opt_.out_dir + "/eval_before.json", before.to_json().dump(2) + "\n");
      s_->stage = Stage::joint;
      save_checkpoint();
    }
    if (s_->stage == Stage::planner) {
      train_planner(false);
      s_->stage = opt_.no_joint ? Stage::done : Stage::joint;
      s_->epoch = 0;
      save_checkpoint();
    }
    if (s_->stage == Stage::joint) {
      if (opt_.no_joint) {
        s_->stage = Stage::done;
      } else {
        train_planner(true);
        s_->stage = Stage::done;
        s_->epoch = 0;
      }
    }
  }
  s_->stage = Stage::done;
  save_checkpoint();
  EvalReport rep = evaluate(opt_.config["eval"]["episodes"]);
  write_file_atomic(opt_.out_dir + "/eval.json", rep.to_json().dump(2) + "\n");
  return rep;
}

// ------------------------------------------------------------------ checkpoints

void Trainer::save_checkpoint() {
  sdk::Writer w;
  w.put(kStateMagic);
  w.put(kStateVersion);
  w.put_string(opt_.config.dump());
  w.put_string(name_of(s_->stage));
  w.put(s_->epoch);
  w.put(s_->skill);
  w.put(s_->skill_steps);
  w.put(s_->env_steps);
  w.put(s_->episodes);
  w.put(s_->rng);
  w.put<uint64_t>(s_->rows.size());
  for (const auto& r : s_->rows) w.put_string(r);
  w.put(s_->best_score);
  w.put(s_->best_epoch);
  w.put_vector(s_->best);
  w.put_vector(s_->restart_from);
  w.put(s_->best_shortfall);
  save_components(w);
  std::vector<uint8_t> file = seal_checkpoint(w.bytes);
  write_file_atomic(opt_.out_dir + "/checkpoint.bin", file.data(), file.size());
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
    State s = read_state(r, version);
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
    const State s = read_state(r, version);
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
    h.stage = name_of(read_state(r, h.version).stage);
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
