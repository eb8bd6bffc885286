// pretrain | train | eval: the training stages and evaluation of a run directory.
#include <algorithm>
#include <csignal>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "hilorl/core/checkpoint.hpp"
#include "hilorl/core/run_config.hpp"
#include "hilorl/core/trainer.hpp"

namespace hilorl::cli {

namespace {

// The evaluation episodes one by one, for reading failures: which options ran, for how long, on
// which predicates.
nlohmann::json trace_json(const Hierarchy& h, const std::vector<Episode>& eps, uint64_t first_seed) {
  nlohmann::json preds = nlohmann::json::array(), out = nlohmann::json::array();
  for (const auto& p : h.predicate_texts()) preds.push_back({{"id", p.id}, {"text", p.text}});
  for (size_t i = 0; i < eps.size(); ++i) {
    const Episode& e = eps[i];
    nlohmann::json m = nlohmann::json::object(), decisions = nlohmann::json::array();
    for (size_t k = 0; k < e.metrics.size(); ++k) m[h.metric_names()[k]] = e.metrics[k];
    for (const Volley& v : e.volleys) {
      std::vector<uint32_t> truths;
      for (uint32_t p = 0; p < v.preds.size(); ++p)
        if (v.preds[p] > 0.5) truths.push_back(p);
      decisions.push_back({{"option", h.option_names()[v.option]}, {"steps", v.steps}, {"true", truths}});
    }
    out.push_back({{"episode", i}, {"seed", first_seed + i}, {"return", e.ret}, {"length", e.length},
                   {"metrics", m}, {"decisions", decisions}});
  }
  return {{"options", h.option_names()}, {"predicates", preds}, {"episodes", out}};
}

std::atomic<bool> g_interrupt{false};

void on_sigint(int) { g_interrupt = true; }

std::string fmt_duration(double s) {
  char buf[32];
  if (s >= 3600) std::snprintf(buf, sizeof buf, "%dh%02dm", int(s / 3600), int(s / 60) % 60);
  else if (s >= 60) std::snprintf(buf, sizeof buf, "%dm%02ds", int(s / 60), int(s) % 60);
  else std::snprintf(buf, sizeof buf, "%.0fs", s);
  return buf;
}

void print_progress(const Progress& p) {
  std::string m;
  for (const char* k : {"success", "skill_success", "mean_return", "mean_length", "m_crashed", "m_speed", "temperature"}) {
    auto it = p.metrics.find(k);
    if (it == p.metrics.end()) continue;
    char buf[64];
    std::snprintf(buf, sizeof buf, "  %s %.3f", k[0] == 'm' && k[1] == '_' ? k + 2 : k, it->second);
    m += buf;
  }
  std::fprintf(stderr, "[%s %u/%u] %llu steps, %.0f steps/s, ETA %s%s\n", p.stage.c_str(), p.epoch, p.epochs,
               static_cast<unsigned long long>(p.env_steps), p.steps_per_second, fmt_duration(p.eta_seconds).c_str(),
               m.c_str());
}

}  // namespace

void print_eval(const EvalReport& r, const std::string& title) {
  std::printf("%s: %u episodes, mean length %.2f, mean return %.3f  (%.0f steps/s)\n", title.c_str(), r.episodes,
              r.length.mean, r.ret.mean, r.steps_per_second);
  for (const auto& [k, v] : r.metrics)
    std::printf("  %-16s %.4f  [%.4f, %.4f]\n", k.c_str(), v.mean, v.low, v.high);
  if (!r.option_share.empty()) {
    std::printf("  option share:");
    for (const auto& [k, v] : r.option_share) std::printf(" %s %.2f", k.c_str(), v);
    std::printf("\n");
  }
  if (!r.terminated_in.empty()) {
    std::printf("  terminated in: ");
    for (const auto& [k, v] : r.terminated_in) std::printf(" %s %.3f", k.c_str(), v);
    std::printf("  (fraction of the episodes)\n");
  }
}

TrainSetup::TrainSetup(CLI::App* cmd) {
  cmd->add_option("--config", config_file, "A run config (JSON file); see docs/config.md");
  cmd->add_option("--env", env, "Environment id; selects its embedded preset");
  cmd->add_option("--set", sets, "Override a config key: key.path=value (repeatable)");
  cmd->add_option("--out", out, "Run directory (default runs/<env>-s<seed>)");
  seed_opt = cmd->add_option("--seed", seed, "Seed (overrides the config's)")->check(at_least(0));
  workers_opt = cmd->add_option("--workers", workers,
                                "Worker threads: the skills' pre-training runs, the rollouts, the validations and the "
                                "evaluation (results do not depend on it)")
                    ->check(at_least(1));
  cmd->add_flag("--resume", resume, "Continue from the run directory's checkpoint");
}

TrainOptions TrainSetup::options(const std::string& from_run) const {
  std::vector<std::string> s = sets;
  if (seed_opt && seed_opt->count()) s.push_back("seed=" + std::to_string(seed));
  if (workers_opt->count()) s.push_back("workers=" + std::to_string(workers));
  TrainOptions o;
  const std::string file = config_file.empty() ? "" : read_config_file(config_file);
  if (from_run.empty()) {
    o.config = resolve_run_config(env, file, s, config_file);
  } else {
    if (!env.empty()) throw Error("--from: the environment is the source run's; drop --env (change its config with --set)");
    const nlohmann::json base = read_config_json(from_run + "/config.json");
    o.config = resolve_run_config_over(base, file, s, config_file);
    o.from_run = from_run;
  }
  o.out_dir = out.empty() ? "runs/" + o.config["env"]["id"].get<std::string>() + "-s" + std::to_string(o.config["seed"].get<uint64_t>()) : out;
  o.resume = resume;
  // Under mpirun the ranks share the run; rank 0 shows the progress and writes the files.
  if (cluster().size() > 1) o.cluster = &cluster();
  if (cluster().rank() == 0) o.progress = print_progress;
  o.interrupt = &g_interrupt;
  return o;
}

EvalReport run_training(Context& ctx, TrainOptions o) {
  EvalReport r;
  interruptible([&] {
    Trainer t(ctx.registry(), o);
    if (cluster().rank() == 0) std::fprintf(stderr, "run directory: %s\n", t.out_dir().c_str());
    r = t.run();
  });
  return r;
}

void interruptible(const std::function<void()>& work) {
  g_interrupt = false;
  auto previous = std::signal(SIGINT, on_sigint);
  try {
    work();
    std::signal(SIGINT, previous);
  } catch (const Interrupted& e) {
    std::signal(SIGINT, previous);
    std::fprintf(stderr, "hilorl: %s\n", e.what());
    std::exit(130);
  } catch (...) {
    std::signal(SIGINT, previous);
    throw;
  }
}

void add_train(CLI::App& app, Context& ctx) {
  auto* pre = app.add_subcommand("pretrain", "Stage 1 only: pre-train one option policy per environment skill");
  auto pre_setup = std::make_shared<TrainSetup>(pre);
  pre->callback([&ctx, pre_setup] {
    TrainOptions o = pre_setup->options();
    o.pretrain_only = true;
    run_training(ctx, o);
    if (cluster().rank() == 0) std::printf("pre-trained pool: %s/pretrained\n", o.out_dir.c_str());
  });

  auto* cmd = app.add_subcommand("train", "Train: pre-train the options, the planner (HiLoRL*), then jointly (HiLoRL)");
  auto setup = std::make_shared<TrainSetup>(cmd);
  auto no_joint = std::make_shared<bool>(false), flat = std::make_shared<bool>(false), json = std::make_shared<bool>(false);
  auto pool = std::make_shared<std::string>(), from = std::make_shared<std::string>();
  cmd->add_flag("--no-joint", *no_joint, "Stop after planner training (the paper's HiLoRL*)");
  cmd->add_flag("--flat", *flat, "Train the flat baseline: one policy on the environment reward, no planner");
  cmd->add_option("--pool", *pool, "Load pre-trained options from DIR/pretrained (skip stage 1)");
  cmd->add_option("--from", *from,
                  "Fine-tune: start joint training from run DIR's trained planner and options, under DIR's config "
                  "changed by --config / --set (e.g. the env's; joint.train_planner=false freezes the planner); "
                  "writes eval_before.json too")
      ->excludes("--pool");
  cmd->add_flag("--json", *json, "Print the evaluation as JSON");
  for (CLI::App* c : {pre, cmd})
    c->footer("Under mpirun (mpirun -np N hilorl " + c->get_name() +
              " ...), the ranks share every epoch's episodes, the validations and the evaluation; the numbers are "
              "those of one process, rank 0 writes the run directory, and --resume continues on any number of ranks "
              "(docs/scaling.md).");
  cmd->callback([&ctx, setup, no_joint, flat, pool, from, json] {
    TrainOptions o = setup->options(*from);
    o.no_joint = *no_joint;
    o.flat = *flat;
    if (!pool->empty()) o.pool_dir = *pool + "/pretrained";
    if (!o.from_run.empty() && o.no_joint) throw Error("--from fine-tunes in the joint stage; it cannot be combined with --no-joint");
    EvalReport r = run_training(ctx, o);
    if (cluster().rank() != 0) return;
    if (*json) std::printf("%s\n", r.to_json().dump(2).c_str());
    else print_eval(r, "evaluation");
    std::printf("run directory: %s\n", o.out_dir.c_str());
  });

  auto* ev = app.add_subcommand("eval", "Evaluate a run directory over seeded episodes (deterministic decisions)");
  auto run_dir = std::make_shared<std::string>();
  auto episodes = std::make_shared<uint32_t>(100);
  auto ev_json = std::make_shared<bool>(false);
  auto ev_workers = std::make_shared<int>(0);
  auto ev_option = std::make_shared<std::string>();
  auto ev_automaton = std::make_shared<std::string>();
  auto ev_trace = std::make_shared<std::string>();
  ev->add_option("--run", *run_dir, "Run directory")->required();
  ev->add_option("--option", *ev_option,
                 "Evaluate this option policy acting alone on the environment's episodes instead of the hierarchy "
                 "(the episodes pretrain.restarts scores its runs on)");
  ev->add_option("--automaton", *ev_automaton,
                 "Drive the options with this automaton file (RUN/automaton/automaton.json or an edited copy) instead of "
                 "the planner, on the automaton replay's held-out episodes (default: automaton.replay_episodes of "
                 "them), and compare with the planner on the same episodes")
      ->excludes("--option");
  ev->add_option("--trace", *ev_trace,
                 "Also write every episode to this JSON file: its environment seed, return, length, final metrics "
                 "and decisions (option, steps, the predicates true at the decision), with the option and "
                 "predicate names")
      ->excludes("--option")
      ->excludes("--automaton");
  ev->add_option("--episodes", *episodes, "Episodes")->capture_default_str()->check(at_least(1));
  ev->add_option("--workers", *ev_workers, "Rollout worker threads (default: the run's)")->check(at_least(1));
  ev->add_flag("--json", *ev_json,
              "Print JSON (episodes, mean_return, mean_length, metrics with 95 % intervals, option_share, terminated_in; "
              "with --automaton: replay.json's, the automaton's and the planner's evaluations and their agreement)");
  ev->callback([&ctx, ev, run_dir, episodes, ev_json, ev_workers, ev_option, ev_automaton, ev_trace] {
    auto t = Trainer::open_run(ctx.registry(), *run_dir, *ev_workers);
    if (!ev_automaton->empty()) {
      const auto& cfg = t->config();
      const uint32_t n = ev->count("--episodes") ? *episodes : cfg["automaton"]["replay_episodes"].get<uint32_t>();
      const Automaton a = load_automaton_file(t->hierarchy(), *ev_automaton);
      const ReplayResult r = replay(t->hierarchy(), a, n, VolleyParams::from(cfg), replay_seed(cfg));
      if (*ev_json) std::printf("%s\n", r.to_json().dump(2).c_str());
      else print_replay(r);
      return;
    }
    EvalReport r;
    if (!ev_trace->empty()) {
      std::vector<Episode> eps;
      r = t->evaluate(*episodes, &eps);
      write_file_atomic(*ev_trace, trace_json(t->hierarchy(), eps, t->evaluation_seed()).dump(1) + "\n");
    } else if (ev_option->empty()) {
      r = t->evaluate(*episodes);
    } else {
      const auto& names = t->hierarchy().option_names();
      const auto it = std::find(names.begin(), names.end(), *ev_option);
      if (it == names.end()) {
        std::string known;
        for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
        throw Error("--option '" + *ev_option + "': " + *run_dir + " has no such option (its options: " + known + ")");
      }
      r = t->evaluate_option(static_cast<uint32_t>(it - names.begin()), *episodes);
    }
    if (*ev_json) std::printf("%s\n", r.to_json().dump(2).c_str());
    else print_eval(r, *run_dir);
  });
}

}  // namespace hilorl::cli
