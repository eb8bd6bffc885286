// Stages 2 and 3: planner training (Algorithm 1: the options fixed, PPO on the volley rewards;
// HiLoRL*) and joint training (Algorithms 1 and 2: every epoch also updates the options on the
// surrogate reward of Eq. 4; HiLoRL). One epoch: roll out the episodes, update the planner by PPO,
// update the options (joint), advance the planner's schedule, validate (model selection), log
// and checkpoint.
#include <condition_variable>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>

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
  // Planner training leaves the options as they are: a checkpoint saves them once.
  if (!joint)
    for (auto& o : h_->master().options) pool_state_.push_back(o->save(HLR_POLICY_SAVE_REPLAY));
  struct Forget {
    std::vector<std::vector<uint8_t>>& state;
    ~Forget() { state.clear(); }
  } forget{pool_state_};
  // With several workers (and no MPI ranks, which share the validations instead) the runs train
  // side by side.
  if (p.runs.count > 1 && h_->workers() > 1 && !opt_.cluster && p.runs.within(s_->epoch) == 0 && s_->epoch < epochs)
    train_runs_side_by_side(p, stage);
  while (s_->epoch < epochs) {
    check_interrupt();
    const uint32_t run = p.runs.run(s_->epoch), within = static_cast<uint32_t>(p.runs.within(s_->epoch));
    if (run > 0 && within == 0) restart(run);
    const Metrics m = planner_epoch(p, run, within);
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

// One epoch: roll out the episodes, update the planner by PPO, update the options (joint), advance
// the planner's schedule, validate when select says so.
Metrics Trainer::planner_epoch(const PlannerStageParams& p, uint32_t run, uint32_t within) {
  const std::vector<Episode> episodes = roll_out(p, run, within);
  check_interrupt();
  Metrics m = update_planner(p, episodes);
  const double success = count_episodes(episodes, m);
  if (p.joint) update_options(p, episodes, m);
  if (p.train_planner) {  // the planner's annealing advances on an epoch that succeeds
    const bool succeeded = success >= p_->success_threshold;
    m["temperature"] = h_->master().planner->schedule(HLR_SCHEDULE_EPOCH, succeeded).temperature;
  }
  h_->sync_replicas(p.joint);
  if (p.select.validates(within + 1, static_cast<uint32_t>(p.runs.length))) validate(p.select, s_->epoch + 1, m);
  return m;
}

// One run of a stage with restarts, trained on a scratch trainer (its own hierarchy) from the
// stage's start: the rows it would record, with each epoch's steps and episodes, its best
// validation and its end state.
struct Trainer::StageRun {
  std::vector<Metrics> rows;
  std::vector<uint64_t> env_steps, episodes;
  std::optional<Candidate> best;
  std::vector<uint8_t> end;
};

Trainer::StageRun Trainer::train_run(const PlannerStageParams& p, uint32_t run, const std::vector<uint8_t>& start) {
  restore(start);
  if (run > 0) s_->rng = Rng::derive(s_->rng, run);  // as restart() does
  s_->selection = Selection{};
  StageRun out;
  const uint32_t length = static_cast<uint32_t>(p.runs.length);
  for (uint32_t within = 0; within < length; ++within) {
    check_interrupt();
    s_->epoch = run * length + within;
    const uint64_t steps = s_->env_steps, episodes = s_->episodes;
    out.rows.push_back(planner_epoch(p, run, within));
    out.env_steps.push_back(s_->env_steps - steps);
    out.episodes.push_back(s_->episodes - episodes);
  }
  out.best = s_->selection.release();
  out.end = snapshot();
  return out;
}

// The stage's remaining runs, each on a scratch trainer, as many at once as there are workers
// (each with its share of them); then, in run order, each run's rows are recorded, its best
// validation offered to the stage's selection (the sequential rule's result: the last of the
// best), its end state taken and a checkpoint written — what the runs one after another give.
void Trainer::train_runs_side_by_side(const PlannerStageParams& p, const std::string& stage) {
  const uint32_t count = p.runs.count, first = p.runs.run(s_->epoch), epochs = static_cast<uint32_t>(p.runs.total());
  const int threads = std::min<int>(h_->workers(), static_cast<int>(count - first));
  const int each = std::max(1, h_->workers() / threads);
  const std::vector<uint8_t> start = s_->selection.start();
  std::vector<std::optional<StageRun>> done(count);
  std::mutex mutex;
  std::condition_variable changed;
  std::exception_ptr failed;
  bool stop = false;
  uint32_t next = first;
  const auto work = [&] {
    try {
      Trainer scratch(*this, each);
      for (;;) {
        uint32_t r;
        {
          std::lock_guard<std::mutex> lock(mutex);
          if (stop || next >= count) return;
          r = next++;
        }
        StageRun result = scratch.train_run(p, r, start);
        std::lock_guard<std::mutex> lock(mutex);
        done[r] = std::move(result);
        changed.notify_all();
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex);
      if (!failed) failed = std::current_exception();
      stop = true;
      changed.notify_all();
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) pool.emplace_back(work);
  try {
    for (uint32_t r = first; r < count; ++r) {
      StageRun run;
      {
        std::unique_lock<std::mutex> lock(mutex);
        changed.wait(lock, [&] { return stop || done[r].has_value(); });
        if (!done[r]) break;
        run = std::move(*done[r]);
        done[r].reset();
      }
      recording_decided_ = true;  // the run's rows come at once: no ETA from them
      for (size_t e = 0; e < run.rows.size(); ++e) {
        s_->env_steps += run.env_steps[e];
        s_->episodes += run.episodes[e];
        ++s_->epoch;
        record(stage, s_->epoch, epochs, run.rows[e]);
      }
      recording_decided_ = false;
      if (run.best) s_->selection.offer(run.best->score, run.best->shortfall, run.best->epoch, [&] { return std::move(run.best->state); });
      restore(run.end);
      if (s_->epoch < epochs) save_checkpoint();
    }
  } catch (...) {
    std::lock_guard<std::mutex> lock(mutex);
    if (!failed) failed = std::current_exception();
  }
  {
    std::lock_guard<std::mutex> lock(mutex);
    stop = true;
    changed.notify_all();
  }
  for (auto& t : pool) t.join();
  if (failed) std::rethrow_exception(failed);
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
