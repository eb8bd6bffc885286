// report: the run report, one self-contained HTML page (DIR/report.html).
#include <cstdio>
#include <filesystem>

#include "cli.hpp"
#include "hilorl/core/report.hpp"
#include "hilorl/core/rng.hpp"
#include "hilorl/core/seed_streams.hpp"
#include "hilorl/core/volley.hpp"

namespace hilorl::cli {

std::string write_run_report(Trainer* t, const std::string& run_dir, uint32_t frames) {
  ReportInputs in;
  if (frames == 0) {
    in.frames_note = "Frames not requested (--frames 0).";
  } else if (!t) {
    in.frames_note = "No frames: the trained run could not be loaded.";
  } else {
    try {
      const VolleyParams vp = VolleyParams::from(t->config());
      // The first evaluation episode (Trainer::evaluate seeds its episodes the same way).
      in.frames = render_episode_frames(t->hierarchy(), vp, Rng::derive(t->config()["seed"], stream::kEvaluation), frames);
      if (in.frames.empty())
        in.frames_note = "No frames: " + t->config()["env"]["id"].get<std::string>() + " cannot render (no hilorl.env.render-svg/1).";
    } catch (const std::exception& e) {
      in.frames_note = std::string("No frames: ") + e.what();
      std::fprintf(stderr, "hilorl report: warning: %s\n", in.frames_note.c_str());
    }
  }
  return write_report(run_dir, in);
}

void add_report(CLI::App& app, Context& ctx) {
  auto* cmd = app.add_subcommand("report", "Write RUN/report.html: learning curves, evaluation, automaton, rendered "
                                           "frames and config on one self-contained page");
  auto run_dir = std::make_shared<std::string>();
  auto frames = std::make_shared<uint32_t>(6);
  cmd->add_option("--run", *run_dir, "Run directory")->required();
  cmd->add_option("--frames", *frames, "Environment frames of one evaluation episode (0 = none; needs the checkpoint)")
      ->capture_default_str();
  cmd->callback([&ctx, run_dir, frames] {
    // Every run directory has its config.json from its first step on; anything else is a mistake.
    if (!std::filesystem::is_regular_file(*run_dir + "/config.json"))
      throw Error("--run: " + *run_dir + " is not a run directory (it has no config.json)");
    std::unique_ptr<Trainer> t;
    if (*frames > 0) {
      try {
        t = Trainer::open_run(ctx.registry(), *run_dir, 1);
      } catch (const std::exception& e) {
        // The files alone still make a report (e.g. a run still training, or missing plugins).
        std::fprintf(stderr, "hilorl report: warning: no frames: %s\n", e.what());
      }
    }
    std::printf("report: %s\n", write_run_report(t.get(), *run_dir, *frames).c_str());
  });
}

}  // namespace hilorl::cli
