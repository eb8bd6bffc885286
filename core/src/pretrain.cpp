// Stage 1: skill pre-training. Each option policy learns its environment skill, on its skill's
// episodes and reward, until its deterministic evaluation reaches pretrain.success or its budget
// is spent; the skills (and their restarts) train side by side on the workers; the pool is the
// options they leave.
#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>

#include "hilorl/core/checkpoint.hpp"
#include "hilorl/cpp/config.hpp"
#include "trainer_state.hpp"

namespace hilorl {

namespace {

// pretrain.handover names skills: {"reach": ["approach", "grab"]} starts a share of reach's
// episodes where the learned approach and grab, run in that order, hand over. Each predecessor
// pre-trains before the skill (skills pre-train in the environment's order).
std::vector<std::vector<uint32_t>> read_handover(const nlohmann::json& handover, const std::vector<std::string>& names) {
  std::vector<std::vector<uint32_t>> from(names.size());
  const auto index = [&](const std::string& name, const std::string& where) {
    const auto it = std::find(names.begin(), names.end(), name);
    if (it == names.end()) {
      std::string known;
      for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
      throw Error("config key '" + where + "': no skill '" + name + "' (the skills: " + known + ")");
    }
    return static_cast<uint32_t>(it - names.begin());
  };
  for (const auto& [skill, chain] : handover.items()) {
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
      from[k].push_back(j);
    }
  }
  return from;
}

}  // namespace

PretrainParams PretrainParams::from(const nlohmann::json& cfg, const std::vector<std::string>& skills) {
  const auto& pc = cfg["pretrain"];
  PretrainParams p{.eval_every = pc["eval_every"],
                   .episode_steps = pc["episode_steps"],
                   .eval_episodes = pc["eval_episodes"],
                   .updates_per_step = pc["updates_per_step"],
                   .success = pc["success"],
                   .confirm_episodes = pc["confirm_episodes"],
                   .keep_best = pc["keep_best"],
                   .runs = {pc["steps"].get<uint64_t>(), pc["restarts"].get<uint32_t>()},
                   .restart_episodes = pc["restart_episodes"],
                   .handover = {},
                   .handover_share = pc["handover_share"],
                   .fine_tune = pc["fine_tune"]};
  // Ranges are checked with the config (run_config.cpp); these are the keys that depend on others.
  if (p.runs.count > 1 && p.keep_best)
    throw Error("config keys 'pretrain.restarts' and 'pretrain.keep_best' exclude each other: a skill keeps its best run "
                "or its best evaluation, not both");
  if (p.runs.count > 1 && p.restart_episodes == 0)
    throw Error("config key 'pretrain.restart_episodes' must be at least 1: the best run is chosen on them");
  if (!skills.empty()) p.handover = read_handover(pc["handover"], skills);
  return p;
}

// Skill k in runs of pretrain.steps steps, each in chunks of pretrain.eval_every steps followed
// by an evaluation. A skill that misses its target within a run is trained again from its start,
// up to pretrain.restarts runs (each on its own episodes), and keeps the run whose option, acting
// alone on the environment's own episodes, has the best mean return; with pretrain.keep_best
// instead, the evaluation that scored best.
//
// Every run of every skill is its own piece of work (SkillRun): it starts from the skill's start
// state and the learned options of its pretrain.handover predecessors, runs on one worker's
// environment and option instances, and depends on nothing else. The workers take the runs in
// order (the first run of every skill, then the second, ...) as soon as their predecessors are
// decided, so a skill's restarts run speculatively beside each other and beside other skills.
// The skills are then decided in order, each as the sequential rule decides it (the first run
// that reaches the target, else the best of all runs), its rows recorded and a checkpoint
// written. The numbers do not depend on the number of workers.
struct Trainer::SkillRun {
  std::vector<Metrics> evals;                // the run's evaluations, one per chunk
  std::vector<uint64_t> env_steps, episodes;  // each chunk's environment steps and episodes
  bool reached = false;
  double alone = 0;            // with restarts, a run that ends short: its option's alone return
  std::vector<uint8_t> state;  // the option at the run's end (keep_best: its kept evaluation's)
  uint32_t kept_evaluation = 0;  // keep_best: the evaluation kept when not the last (0: none)
  double kept_success = 0;
};

namespace {

// Thrown inside a run of a skill that has been decided without it.
struct Cancelled {};

}  // namespace

void Trainer::pretrain() {
  if (s_->skill_steps != 0 || s_->epoch != 0)
    throw Error(opt_.out_dir + "/checkpoint.bin was written within a skill's pre-training by an older build; this build "
                               "continues pre-training from the start of a skill: train into a new run directory");
  const uint32_t K = h_->option_count(), R = p_->pretrain.runs.count, first = s_->skill;
  // What a checkpoint holds for each option while the workers train: its start state until its
  // skill is decided, then the state it keeps.
  pool_state_.clear();
  for (auto& o : h_->master().options) pool_state_.push_back(o->save(HLR_POLICY_SAVE_REPLAY));
  std::vector<std::vector<std::optional<SkillRun>>> runs(K, std::vector<std::optional<SkillRun>>(R));
  std::vector<std::vector<bool>> taken(K, std::vector<bool>(R, false));
  std::vector<char> decided(K, 0);
  std::unique_ptr<std::atomic<bool>[]> cancel(new std::atomic<bool>[K]);
  for (uint32_t k = 0; k < K; ++k) decided[k] = k < first, cancel[k] = false;
  std::mutex mutex;
  std::condition_variable changed;
  std::exception_ptr failed;
  bool stop = false;
  // An earlier run of skill k has reached the target: the later ones are not needed.
  const auto reached_before = [&](uint32_t k, uint32_t r) {
    for (uint32_t q = 0; q < r; ++q)
      if (runs[k][q] && runs[k][q]->reached) return true;
    return false;
  };
  const auto ready = [&](uint32_t k) {
    for (uint32_t j : p_->pretrain.handover[k])
      if (!decided[j]) return false;
    return true;
  };
  const auto work = [&](int wi) {
    std::unique_lock<std::mutex> lock(mutex);
    for (;;) {
      int found_k = -1, found_r = -1;
      bool left = false;
      for (uint32_t r = 0; r < R && found_k < 0; ++r)
        for (uint32_t k = first; k < K && found_k < 0; ++k) {
          if (decided[k] || taken[k][r] || reached_before(k, r)) continue;
          left = true;
          if (ready(k)) found_k = static_cast<int>(k), found_r = static_cast<int>(r);
        }
      if (stop || (!left && found_k < 0)) return;
      if (found_k < 0) {
        changed.wait(lock);
        continue;
      }
      const uint32_t k = found_k, r = found_r;
      taken[k][r] = true;
      Worker& w = h_->worker(wi);
      w.options[k]->load(pool_state_[k]);
      for (uint32_t j : p_->pretrain.handover[k]) w.options[j]->load(pool_state_[j]);
      lock.unlock();
      std::optional<SkillRun> result;
      std::exception_ptr error;
      try {
        result = run_skill(w, k, r, cancel[k]);
      } catch (const Cancelled&) {
      } catch (...) {
        error = std::current_exception();
      }
      lock.lock();
      if (error && !failed) failed = error, stop = true;
      if (result) runs[k][r] = std::move(result);
      changed.notify_all();
    }
  };
  std::vector<std::thread> threads;
  const int nw = std::max(1, std::min<int>(h_->workers(), static_cast<int>((K - first) * R)));
  for (int wi = 0; wi < nw; ++wi) threads.emplace_back(work, wi);
  try {
    for (uint32_t k = first; k < K; ++k) {
      std::unique_lock<std::mutex> lock(mutex);
      // Skill k is decided once a run reaches the target with all runs before it done, or all are done.
      const auto decidable = [&] {
        for (uint32_t r = 0; r < R; ++r) {
          if (!runs[k][r]) return false;
          if (runs[k][r]->reached) return true;
        }
        return true;
      };
      changed.wait(lock, [&] { return stop || decidable(); });
      if (stop) break;
      std::vector<SkillRun> done;
      for (uint32_t r = 0; r < R && runs[k][r]; ++r) {
        done.push_back(std::move(*runs[k][r]));
        if (done.back().reached) break;
      }
      lock.unlock();
      std::vector<uint8_t> kept = decide_skill(k, done);
      lock.lock();
      pool_state_[k] = std::move(kept);
      decided[k] = 1;
      cancel[k] = true;
      s_->skill = k + 1;
      changed.notify_all();
      lock.unlock();
      if (s_->skill < K) save_checkpoint();  // resumes at the next skill
    }
  } catch (...) {
    std::lock_guard<std::mutex> lock(mutex);
    if (!failed) failed = std::current_exception();
    stop = true;
    changed.notify_all();
  }
  {
    std::lock_guard<std::mutex> lock(mutex);
    stop = true;
    changed.notify_all();
  }
  for (auto& t : threads) t.join();
  if (failed) {
    pool_state_.clear();
    std::rethrow_exception(failed);
  }
  for (uint32_t k = 0; k < K; ++k) h_->master().options[k]->load(pool_state_[k]);
  pool_state_.clear();
  h_->sync_replicas(true);
  write_pool();
}

// Run r of skill k's pre-training on worker w, whose option k holds the skill's start state and
// whose predecessors' options (pretrain.handover) their learned ones.
Trainer::SkillRun Trainer::run_skill(Worker& w, uint32_t k, uint32_t r, const std::atomic<bool>& cancel) {
  const PretrainParams& p = p_->pretrain;
  Policy& policy = *w.options[k];
  // Each run has its own episodes: the skill's stream, and for a restart that stream's run r.
  uint64_t seeds = Rng::derive(seed_, stream::kSkillEpisodes + k);
  if (r > 0) seeds = Rng::derive(seeds, r);
  SkillRun run;
  Selection best;  // keep_best (runs.count is then 1)
  uint64_t steps = 0, episodes = 0;
  std::vector<double> obs(h_->obs_dim());
  CriticLoss loss;
  Acting acting;
  acting.explore = true;
  acting.skill = k;
  uint64_t chunk_steps = 0;
  acting.on_step = [&](const StepView& s) {
    policy.observe(s.obs, s.act, s.skill_reward, s.next, s.skill_done || s.result.terminated);
    loss.add(policy.update(p.updates_per_step));
    ++steps;
    ++chunk_steps;
  };
  while (!run.reached && steps < p.runs.length) {
    // Skill episodes until the chunk's steps are done, learning at every step.
    const uint64_t chunk_end = std::min<uint64_t>(p.runs.length, steps + p.eval_every);
    uint64_t chunk_episodes = 0;
    chunk_steps = 0;
    loss = {};
    while (steps < chunk_end) {
      check_interrupt();
      if (cancel) throw Cancelled{};
      chunk_steps += start_skill_episode(w, k, seeds + episodes, obs);
      policy.episode_start();
      ++episodes, ++chunk_episodes;
      acting.max_steps = std::min<uint64_t>(p.episode_steps, chunk_end - steps);
      run_policy(*w.env, policy, obs, acting);
    }
    Metrics m;
    loss.put(m);
    const double success = evaluate_skill(w, k, m);
    run.reached = success >= p.success;
    if (p.keep_best && !run.reached)
      best.offer(success, 0, static_cast<uint32_t>(run.evals.size() + 1), [&] { return policy.save(HLR_POLICY_SAVE_REPLAY); });
    if (!run.reached && steps == p.runs.length && p.runs.count > 1)
      run.alone = m["alone_return"] = evaluate_alone(*w.env, policy, h_->option_names()[k], Rng::derive(seed_, stream::kAlone),
                                                     p.restart_episodes)
                                          .ret.mean;
    run.evals.push_back(std::move(m));
    run.env_steps.push_back(chunk_steps);
    run.episodes.push_back(chunk_episodes);
  }
  // keep_best: the policy of the best evaluation, unless that is the last one.
  const auto kept = best.end(static_cast<uint32_t>(run.evals.size()));
  run.state = kept && !run.reached ? std::move(kept->state) : policy.save(HLR_POLICY_SAVE_REPLAY);
  if (kept && !run.reached) run.kept_evaluation = kept->epoch, run.kept_success = kept->score;
  return run;
}

// Skill k's runs as the sequential rule runs them (the last one reached the target, or none
// did): their evaluations become the metrics CSV's rows, and the state the skill keeps is
// returned — the run that reached the target, else the best run by its alone return (the later
// of equals), or with keep_best the run's kept evaluation.
std::vector<uint8_t> Trainer::decide_skill(uint32_t k, std::vector<SkillRun>& runs) {
  const PretrainParams& p = p_->pretrain;
  const std::string& name = h_->option_names()[k];
  const std::string stage = std::string(name_of(s_->stage)) + "/" + name;  // pretrain/ or refresher/
  const uint32_t per_run = static_cast<uint32_t>((p.runs.length + p.eval_every - 1) / p.eval_every);
  uint32_t epoch = 0;
  Selection selection;
  recording_decided_ = true;
  for (uint32_t r = 0; r < runs.size(); ++r) {
    for (size_t e = 0; e < runs[r].evals.size(); ++e) {
      s_->env_steps += runs[r].env_steps[e];
      s_->episodes += runs[r].episodes[e];
      record(stage, ++epoch, per_run * p.runs.count, runs[r].evals[e]);
    }
    if (!runs[r].reached && p.runs.count > 1) selection.offer(runs[r].alone, 0, r + 1, [&] { return runs[r].state; });
  }
  recording_decided_ = false;
  const bool reached = runs.back().reached;
  if (!reached && opt_.progress)
    std::fprintf(stderr, "note: skill '%s' did not reach success %.2f within %llu steps%s\n", name.c_str(), p.success,
                 static_cast<unsigned long long>(p.runs.length), p.runs.count > 1 ? " in any run" : "");
  if (reached) return std::move(runs.back().state);
  if (p.runs.count > 1) {
    auto kept = selection.end(p.runs.count);
    if (!kept) return std::move(runs.back().state);  // the last run is the best
    if (opt_.progress)
      std::fprintf(stderr, "note: skill '%s' keeps its run %u of %u (alone return %.3f)\n", name.c_str(), kept->epoch,
                   p.runs.count, kept->score);
    return std::move(kept->state);
  }
  if (runs.back().kept_evaluation && opt_.progress)
    std::fprintf(stderr, "note: skill '%s' keeps its evaluation %u of %u (success %.3f)\n", name.c_str(),
                 runs.back().kept_evaluation, epoch, runs.back().kept_success);
  return std::move(runs.back().state);
}

// The skill's evaluation, which decides whether its training ends. An evaluation that reaches
// the target may be a lucky one on its few episodes: then the skill stops only if it holds on
// pretrain.confirm_episodes fresh ones too, and is scored by those.
double Trainer::evaluate_skill(Worker& w, uint32_t k, Metrics& m) {
  const PretrainParams& p = p_->pretrain;
  double success = m["skill_success"] = skill_success(w, k, p.eval_episodes, stream::kSkillEvaluation);
  if (success >= p.success && p.confirm_episodes)
    success = m["confirm_success"] = skill_success(w, k, p.confirm_episodes, stream::kSkillConfirmation);
  return success;
}

// A skill episode starts from the skill's own start states (skill_reset) or, for a share
// pretrain.handover_share of them (drawn per episode seed), where the learned options of its
// pretrain.handover predecessors leave the task's episode: from the task's start, each acting
// until its done. A chain that fails starts from the skill's own states. Returns the
// environment steps the predecessors took.
uint64_t Trainer::start_skill_episode(Worker& w, uint32_t skill, uint64_t seed, std::vector<double>& obs) {
  const PretrainParams& p = p_->pretrain;
  uint64_t steps = 0;
  if (!p.handover[skill].empty() && Rng{seed ^ stream::kHandoverDrawSalt}.uniform() < p.handover_share) {
    w.env->reset(seed, obs.data());
    bool handed = true;
    for (uint32_t j : p.handover[skill]) {
      const PolicyRun run = run_option(*w.env, *w.options[j], j, obs);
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
  return skill_success(h_->master(), skill, episodes, seeds);
}

double Trainer::skill_success(Worker& w, uint32_t skill, uint32_t episodes, uint64_t seeds) {
  std::vector<double> obs(h_->obs_dim());
  Acting acting;
  acting.skill = skill;
  acting.max_steps = p_->pretrain.episode_steps;
  uint32_t reached = 0;
  for (uint32_t e = 0; e < episodes; ++e) {
    start_skill_episode(w, skill, Rng::derive(seed_, seeds) + e, obs);
    reached += run_policy(*w.env, *w.options[skill], obs, acting).done;
  }
  return episodes ? static_cast<double>(reached) / episodes : 0.0;
}

void Trainer::write_pool() {
  if (!writes()) return;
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

}  // namespace hilorl
