// Stage 1: skill pre-training. Each option policy learns its environment skill in turn, on its
// skill's episodes and reward, until its deterministic evaluation reaches pretrain.success or
// its budget is spent; the pool is the options it leaves.
#include <algorithm>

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

void Trainer::pretrain() {
  while (s_->skill < h_->option_count()) {
    pretrain_skill(s_->skill);
    ++s_->skill, s_->skill_steps = 0, s_->epoch = 0;
    if (s_->skill < h_->option_count()) save_checkpoint();  // resumes at the next skill
  }
  h_->sync_replicas(true);
  write_pool();
}

// Skill k in chunks of pretrain.eval_every steps, each followed by an evaluation. A skill that
// misses its target within the budget is trained again from its start, up to pretrain.restarts
// runs (each on its own episodes: skill_steps runs on across them), and keeps the run whose
// option, acting alone on the environment's own episodes, has the best mean return; with
// pretrain.keep_best instead, the evaluation that scored best.
void Trainer::pretrain_skill(uint32_t k) {
  const PretrainParams& p = p_->pretrain;
  Policy& policy = *h_->master().options[k];
  const std::string& name = h_->option_names()[k];
  const std::string stage = std::string(name_of(s_->stage)) + "/" + name;  // pretrain/ or refresher/
  const auto save_policy = [&] { return policy.save(HLR_POLICY_SAVE_REPLAY); };
  const uint32_t evaluations = static_cast<uint32_t>((p.runs.length + p.eval_every - 1) / p.eval_every) * p.runs.count;
  if (p.runs.count > 1 && s_->skill_steps == 0) s_->selection.set_start(save_policy());
  bool reached = false;
  while (!reached && s_->skill_steps < p.runs.total()) {
    const uint32_t run = p.runs.run(s_->skill_steps);
    const uint64_t run_end = p.runs.end_of_run(s_->skill_steps);
    Metrics m;
    train_skill(k, std::min<uint64_t>(run_end, s_->skill_steps + p.eval_every), m);
    const double success = evaluate_skill(k, m);
    reached = success >= p.success;
    ++s_->epoch;
    if (p.keep_best && !reached) s_->selection.offer(success, 0, s_->epoch, save_policy);
    if (!reached && s_->skill_steps == run_end && p.runs.count > 1) {
      // The run ends short of the target: score it alone, and start the next one afresh.
      const double alone = evaluate_option(k, p.restart_episodes).ret.mean;
      m["alone_return"] = alone;
      s_->selection.offer(alone, 0, run + 1, save_policy);
      if (run + 1 < p.runs.count) policy.load(s_->selection.start());
    }
    record(stage, s_->epoch, evaluations, m);
    if (!reached && s_->skill_steps < p.runs.total()) save_checkpoint();
  }
  if (!reached && opt_.progress)
    std::fprintf(stderr, "note: skill '%s' did not reach success %.2f within %llu steps%s\n", name.c_str(), p.success,
                 static_cast<unsigned long long>(p.runs.length), p.runs.count > 1 ? " in any run" : "");
  // Not reached: the pool gets the policy that evaluated best (keep_best), or the best run
  // (restarts), when that is not the last one. Reached: the policy that reached it.
  const uint32_t last = p.runs.count > 1 ? p.runs.count : s_->epoch;
  if (const auto kept = s_->selection.end(last); kept && !reached) {
    policy.load(kept->state);
    if (opt_.progress)
      std::fprintf(stderr, "note: skill '%s' keeps its %s %u of %u (%s %.3f)\n", name.c_str(),
                   p.runs.count > 1 ? "run" : "evaluation", kept->epoch, last, p.runs.count > 1 ? "alone return" : "success",
                   kept->score);
  }
}

// Skill episodes until skill k has trained to `chunk_end` of its steps, learning at every step.
void Trainer::train_skill(uint32_t k, uint64_t chunk_end, Metrics& m) {
  const PretrainParams& p = p_->pretrain;
  Worker& w = h_->master();
  Policy& policy = *w.options[k];
  std::vector<double> obs(h_->obs_dim());
  CriticLoss loss;
  Acting acting;
  acting.explore = true;
  acting.skill = k;
  acting.on_step = [&](const StepView& s) {
    policy.observe(s.obs, s.act, s.skill_reward, s.next, s.skill_done || s.result.terminated);
    loss.add(policy.update(p.updates_per_step));
    ++s_->skill_steps;
    ++s_->env_steps;
  };
  while (s_->skill_steps < chunk_end) {
    check_interrupt();
    s_->env_steps += start_skill_episode(k, Rng::derive(opt_.config["seed"], stream::kSkillEpisodes + k) + s_->episodes, obs);
    policy.episode_start();
    ++s_->episodes;
    acting.max_steps = std::min<uint64_t>(p.episode_steps, chunk_end - s_->skill_steps);
    run_policy(*w.env, policy, obs, acting);
  }
  loss.put(m);
}

// The skill's evaluation, which decides whether its training ends. An evaluation that reaches
// the target may be a lucky one on its few episodes: then the skill stops only if it holds on
// pretrain.confirm_episodes fresh ones too, and is scored by those.
double Trainer::evaluate_skill(uint32_t k, Metrics& m) {
  const PretrainParams& p = p_->pretrain;
  double success = m["skill_success"] = skill_success(k, p.eval_episodes);
  if (success >= p.success && p.confirm_episodes)
    success = m["confirm_success"] = skill_success(k, p.confirm_episodes, stream::kSkillConfirmation);
  return success;
}

// A skill episode starts from the skill's own start states (skill_reset) or, for a share
// pretrain.handover_share of them (drawn per episode seed), where the learned options of its
// pretrain.handover predecessors leave the task's episode: from the task's start, each acting
// until its done. A chain that fails starts from the skill's own states. Returns the
// environment steps the predecessors took.
uint64_t Trainer::start_skill_episode(uint32_t skill, uint64_t seed, std::vector<double>& obs) {
  const PretrainParams& p = p_->pretrain;
  Worker& w = h_->master();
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
  Worker& w = h_->master();
  std::vector<double> obs(h_->obs_dim());
  Acting acting;
  acting.skill = skill;
  acting.max_steps = p_->pretrain.episode_steps;
  uint32_t reached = 0;
  for (uint32_t e = 0; e < episodes; ++e) {
    start_skill_episode(skill, Rng::derive(opt_.config["seed"], seeds) + e, obs);
    reached += run_policy(*w.env, *w.options[skill], obs, acting).done;
  }
  return episodes ? static_cast<double>(reached) / episodes : 0.0;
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

}  // namespace hilorl
