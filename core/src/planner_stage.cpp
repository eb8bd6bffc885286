// Stages 2 and 3: planner training (Algorithm 1: the options fixed, PPO on the volley rewards;
// HiLoRL*) and joint training (Algorithms 1 and 2: every epoch also updates the options on the
// surrogate reward of Eq. 4; HiLoRL). One epoch: roll out the episodes, update the planner by PPO,
// update the options (joint), advance the planner's schedule, validate (model selection), log
// and checkpoint.
#include "hilorl/core/volley.hpp"
#include "trainer_state.hpp"

namespace hilorl {

PlannerStageParams PlannerStageParams::from(const nlohmann::json& cfg, bool joint, const Hierarchy& h) {
  const std::string section = joint ? "joint" : "planner_training";
  const auto& sc = cfg[section];
  PlannerStageParams p{.joint = joint,
                       .episodes = sc["episodes"],
                       .runs = {sc["epochs"].get<uint32_t>(), sc["select"]["restarts"].get<uint32_t>()},
                       .train_planner = !joint || sc["train_planner"].get<bool>(),
                       .reset_replay = joint && sc["reset_replay"].get<bool>(),
                       .updates_per_step = joint ? sc["updates_per_step"].get<uint32_t>() : 0,
                       .select = SelectParams::from(sc["select"], section + ".select", cfg["env"]["id"], h.metric_names(),
                                                    h.success_metric())};
  return p;
}

void Trainer::train_planner(bool joint) {
  const PlannerStageParams& p = joint ? p_->joint : p_->planner;
  const std::string stage = name_of(joint ? Stage::joint : Stage::planner);
  // With select.restarts R > 1 the stage runs R times from its start state (R x epochs epochs,
  // numbered on), each on its own episodes, and selection keeps the best validation of all.
  const uint32_t epochs = static_cast<uint32_t>(p.runs.total());
  if (s_->epoch == 0 && p.reset_replay) clear_replay();
  if (s_->epoch == 0 && p.runs.count > 1) s_->selection.set_start(snapshot());
  while (s_->epoch < epochs) {
    check_interrupt();
    const uint32_t run = p.runs.run(s_->epoch), within = static_cast<uint32_t>(p.runs.within(s_->epoch));
    if (run > 0 && within == 0) restart(run);
    const std::vector<Episode> episodes = roll_out(p, run, within);
    check_interrupt();
    Metrics m = update_planner(p, episodes);
    const double success = count_episodes(episodes, m);
    if (joint) update_options(p, episodes, m);
    if (p.train_planner) {  // the planner's annealing advances on an epoch that succeeds
      const bool succeeded = success >= p_->success_threshold;
      m["temperature"] = h_->master().planner->schedule(HLR_SCHEDULE_EPOCH, succeeded).temperature;
    }
    h_->sync_replicas(joint);
    if (p.select.validates(within + 1, static_cast<uint32_t>(p.runs.length))) validate(p.select, s_->epoch + 1, m);
    ++s_->epoch;
    record(stage, s_->epoch, epochs, m);
    if (s_->epoch < epochs) save_checkpoint();
  }
  if (const auto kept = s_->selection.end(epochs)) {
    restore(kept->state);
    if (opt_.progress)
      std::fprintf(stderr, "note: %s keeps epoch %u of %u (validation %s %.3f%s)\n", stage.c_str(), kept->epoch, epochs,
                   p.select.by.c_str(), kept->score, kept->shortfall > 0 ? ", the closest to its bounds" : "");
  }
}

// The options' reward changes in the joint stage (the skill's, then Eq. 4's surrogate):
// joint.reset_replay empties their replay buffers rather than mixing the two.
void Trainer::clear_replay() {
  for (auto& o : h_->master().options) o->load(o->save(0));
  h_->sync_replicas(true);
}

// Run `run` > 0 of a stage with restarts starts from the stage's start, with its own PPO shuffles.
void Trainer::restart(uint32_t run) {
  restore(s_->selection.start());
  s_->rng = Rng::derive(s_->rng, run);
}

// The epoch's episodes: seeded per stage, per run and per epoch within the run.
std::vector<Episode> Trainer::roll_out(const PlannerStageParams& p, uint32_t run, uint32_t within) {
  uint64_t base = Rng::derive(opt_.config["seed"], p.joint ? stream::kJointEpisodes : stream::kPlannerEpisodes);
  if (run > 0) base = Rng::derive(base, run);
  base += uint64_t(within) * p.episodes;
  return episodes(base, p.episodes, p.joint ? VolleyMode::joint : VolleyMode::collect);
}

// PPO on the epoch's volleys (none when the planner is frozen: its losses are then 0).
Metrics Trainer::update_planner(const PlannerStageParams& p, const std::vector<Episode>& episodes) {
  PpoStats st;
  if (p.train_planner) {
    Rng rng(s_->rng);
    st = ppo_update(*h_, episodes, p_->ppo, rng);
    s_->rng = rng.state();
  }
  return {{"policy_loss", st.policy_loss}, {"value_loss", st.value_loss}, {"entropy", st.entropy}, {"approx_kl", st.approx_kl}};
}

// Counts the epoch's episodes and steps and adds their means to `m`; returns their success rate
// (0 where the environment measures none), which advances the planner's schedule.
double Trainer::count_episodes(const std::vector<Episode>& episodes, Metrics& m) {
  const EvalReport r = episodes_report(*h_, episodes);
  s_->env_steps += r.steps;
  s_->episodes += episodes.size();
  m.merge(means(r));
  m.try_emplace("success", 0.0);  // the planner's rows always have it
  return m["success"];
}

// Joint training's low level (Algorithm 2): each option learns from the transitions it made
// during the epoch's episodes, joint.updates_per_step updates per step it acted.
void Trainer::update_options(const PlannerStageParams& p, const std::vector<Episode>& episodes, Metrics& m) {
  CriticLoss loss;
  for (uint32_t k = 0; k < h_->option_count(); ++k) {
    uint32_t steps = 0;
    for (const auto& e : episodes) steps += e.option_steps[k];
    if (const uint32_t n = steps * p.updates_per_step) loss.add(h_->master().options[k]->update(n));
  }
  loss.put(m);
}

// Model selection: the components are evaluated on select.episodes validation episodes (seeded
// apart from the evaluation's, the same ones each time) and offered as a candidate, so that the
// stage ends with those that scored best rather than the last.
void Trainer::validate(const SelectParams& select, uint32_t epoch, Metrics& m) {
  const EvalReport v = evaluate_on(Rng::derive(opt_.config["seed"], stream::kValidation), select.episodes);
  m["val_return"] = v.ret.mean;
  if (!select.success_metric.empty()) m["val_success"] = v.metrics.at(select.success_metric).mean;
  for (const auto& [name, stat] : v.metrics) m["val_m_" + name] = stat.mean;
  s_->selection.offer(select.score(v), select.shortfall(v), epoch, [&] { return snapshot(); });
}

}  // namespace hilorl
