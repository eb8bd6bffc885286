// Model selection and restarts, the same for every stage that has them: pre-training's keep_best
// and restarts, planner and joint training's select. A stage offers candidates (a score, how far
// it lies outside select's bounds, a way to save it); the best so far is kept; when the stage
// ends, the kept candidate replaces the stage's last state unless it is that state.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "hilorl/cpp/serial.hpp"

namespace hilorl {

struct EvalReport;

// A stage trained `count` times from its start state, each run `length` units long (steps of
// pre-training, epochs of planner training), the units numbered on across the runs.
struct Runs {
  uint64_t length = 0;
  uint32_t count = 1;
  uint64_t total() const { return length * count; }
  uint32_t run(uint64_t unit) const { return static_cast<uint32_t>(unit / length); }
  uint64_t within(uint64_t unit) const { return unit % length; }
  uint64_t end_of_run(uint64_t unit) const { return (unit / length + 1) * length; }
};

struct Candidate {
  double score = 0;
  double shortfall = 0;        // how far outside select's bounds (0: within them, or none)
  uint32_t epoch = 0;          // when it was scored: an epoch, or a run of a restarted skill
  std::vector<uint8_t> state;  // as the offer's save() made it
};

class Selection {
 public:
  // The one rule of every stage's selection: a candidate is kept, as `save()` makes it, when
  // nothing is kept yet or it beats the kept one: a smaller shortfall, else a score at least as
  // high (the later of equals, which has trained more).
  template <class Save>
  void offer(double score, double shortfall, uint32_t epoch, Save&& save) {
    if (kept_.state.empty() || shortfall < kept_.shortfall || (shortfall == kept_.shortfall && score >= kept_.score))
      kept_ = {score, shortfall, epoch, save()};
  }
  // A stage with restarts: the state each of its runs starts from.
  void set_start(std::vector<uint8_t> state) { start_ = std::move(state); }
  const std::vector<uint8_t>& start() const { return start_; }
  // The stage ends (its last candidate was `last`): the kept candidate when it is not that one;
  // either way the selection is empty again for the next stage.
  std::optional<Candidate> end(uint32_t last);
  // The kept candidate, if any, leaving nothing kept (a run's best, offered on to another selection).
  std::optional<Candidate> release();

  // In a checkpoint; `version` is the checkpoint's format (older ones lack later fields).
  void write(sdk::Writer& w) const;
  void read(sdk::Reader& r, uint32_t version);

 private:
  Candidate kept_;
  std::vector<uint8_t> start_;
};

// A stage's "select" section (planner_training.select, joint.select), checked up front against
// the environment's metrics so that a typo does not surface only after pre-training.
struct SelectParams {
  uint32_t episodes = 0, every = 1, restarts = 1;
  std::string by;
  std::vector<std::pair<std::string, double>> at_most, at_least;
  std::string success_metric;  // the metric "success" names (empty: the environment has none)

  // `key` is the section's config path; `env` the environment's id, for the messages.
  static SelectParams from(const nlohmann::json& section, const std::string& key, const std::string& env,
                           const std::vector<std::string>& metrics, int success_metric);
  // Validation after `epochs_done` epochs of a run of `run_epochs`: every `every` epochs and
  // after the run's last.
  bool validates(uint32_t epochs_done, uint32_t run_epochs) const {
    return episodes && (epochs_done % every == 0 || epochs_done == run_epochs);
  }
  // A validation's value of a quantity select can name: "return", "length", "success" (the
  // environment's success metric) or any of the environment's metrics.
  double value(const EvalReport& v, const std::string& name) const;
  double score(const EvalReport& v) const { return value(v, by); }
  // Within the bounds beats outside them; outside, the smaller total shortfall is better.
  double shortfall(const EvalReport& v) const;
};

}  // namespace hilorl
