// report: the run report, one self-contained HTML page (DIR/report.html).
#include <cstdio>
#include <filesystem>

#include "cli.hpp"
#include "hilorl/core/report.hpp"

namespace hilorl::cli {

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
