#include "hilorl_fetch/fetch_env.hpp"

#include <functional>

namespace hilorl::fetch {

using sdk::Error;

const char* const kFetchDefaultsJson = R"({
  "task": "pick_place",
  "cube_size": 0.05,
  "cube_mass": 2.0,
  "max_episode_steps": 0,
  "lift_height": 0.45,
  "distance_threshold": 0.05,
  "target_range": 0.15,
  "obj_range": 0.15,
  "goal_in_air_probability": 0.5,
  "goal_air_max": 0.45,
  "finger_force": 120.0,
  "friction": 1.0,
  "solver_iterations": 8,
  "substeps": 20,
  "timestep": 0.002,
  "reward": "sparse",
  "progress_scale": 5.0,
  "terminate_on_success": true,
  "initiation_sets": false,
  "chained_skill_starts": false
})";

const char* const kFetchDocsJson = R"json({
    "task": "\"pick_place\", \"pick_place_corner\" or \"pick_lift_place\"",
    "cube_size": "side of the cube, m (0.05 = the gym's)",
    "cube_mass": "kg",
    "max_episode_steps": "the episode's step limit; 0 = the task's own (pick_place 50, the composite tasks 100)",
    "lift_height": "m: the height the composite tasks must lift the cube above (and lift's target)",
    "distance_threshold": "m: the cube within this of the goal is success",
    "target_range": "m: the goal's offset range around the gripper's start",
    "obj_range": "m: the cube's offset range on the table",
    "goal_in_air_probability": "the share of goals placed above the table",
    "goal_air_max": "m: a goal in the air is lifted by U(0, this)",
    "finger_force": "N: the force cap of the finger servos (a closed grasp squeezes with it)",
    "friction": "friction coefficient of the finger pads and the cube",
    "solver_iterations": "constraint solver iterations per substep",
    "substeps": "physics substeps per environment step",
    "timestep": "s per physics substep (20 x 0.002 s = 25 Hz steps)",
    "reward": "\"sparse\" (the gym's: -1 per step until success) or \"progress\" (sparse plus progress_scale x the change of the task progress)",
    "progress_scale": "the weight of the progress term with reward \"progress\"",
    "terminate_on_success": "success ends the episode",
    "initiation_sets": "declare the skills' initiation sets (approach while not held, grab around the cube, lift while held low, reach once lifted)",
    "chained_skill_starts": "each skill's start states also cover what the skill before it hands over"
})json";

namespace {
double positive(const sdk::Config& c, const char* key, double lo, double hi) {
  double v = c.get<double>(key);
  if (!(v >= lo && v <= hi))
    throw Error(HLR_ERR_INVALID_ARGUMENT, c.id() + "." + key + " = " + std::to_string(v) +
                                              " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return v;
}
}  // namespace

TaskConfig parse_config(const sdk::Config& c) {
  TaskConfig t;
  t.kind = c.choice<TaskKind>("task", {{"pick_place", TaskKind::PickPlace},
                                        {"pick_place_corner", TaskKind::PickPlaceCorner},
                                        {"pick_lift_place", TaskKind::PickLiftPlace}});
  // Fingertips sit 1.25 cm below the grip point: smaller cubes cannot be grasped off the table;
  // fully open fingers leave a 10 cm gap.
  t.cube_size = positive(c, "cube_size", 0.026, 0.09);
  t.cube_mass = positive(c, "cube_mass", 0.01, 10.0);
  const int64_t steps = c.get<int64_t>("max_episode_steps");
  if (steps < 0 || steps > 100000)
    throw Error(HLR_ERR_INVALID_ARGUMENT, c.id() + ".max_episode_steps must be in [0, 100000] (0 = task default)");
  // Task defaults: the gym's 50 steps for pick_place; the composite tasks must lift first and
  // are driven through option switches, so they get 100.
  t.max_episode_steps = steps ? static_cast<uint32_t>(steps) : (t.kind == TaskKind::PickPlace ? 50u : 100u);
  t.lift_height = positive(c, "lift_height", 0.4, 1.0);
  t.distance_threshold = positive(c, "distance_threshold", 1e-4, 0.5);
  t.target_range = positive(c, "target_range", 0.0, 0.2);
  t.obj_range = positive(c, "obj_range", 0.08, 0.2);
  t.goal_in_air_probability = positive(c, "goal_in_air_probability", 0.0, 1.0);
  t.goal_air_max = positive(c, "goal_air_max", 0.0, 0.45);
  t.finger_force = positive(c, "finger_force", 1.0, 1000.0);
  t.friction = positive(c, "friction", 0.05, 5.0);
  const int64_t it = c.get<int64_t>("solver_iterations");
  if (it < 1 || it > 1000) throw Error(HLR_ERR_INVALID_ARGUMENT, c.id() + ".solver_iterations must be in [1, 1000]");
  t.solver_iterations = static_cast<uint32_t>(it);
  const int64_t sub = c.get<int64_t>("substeps");
  if (sub < 1 || sub > 1000) throw Error(HLR_ERR_INVALID_ARGUMENT, c.id() + ".substeps must be in [1, 1000]");
  t.substeps = static_cast<uint32_t>(sub);
  t.timestep = positive(c, "timestep", 1e-4, 0.01);
  t.reward = c.choice<RewardKind>(
      "reward", {{"sparse", RewardKind::Sparse}, {"dense", RewardKind::Dense}, {"progress", RewardKind::Progress}});
  t.progress_scale = positive(c, "progress_scale", 0.0, 1000.0);
  t.terminate_on_success = c.get<bool>("terminate_on_success");
  t.initiation_sets = c.get<bool>("initiation_sets");
  t.chained_skill_starts = c.get<bool>("chained_skill_starts");
  t.fingerprint = std::hash<std::string>{}(c.json_value().dump());
  return t;
}

FetchEnv::FetchEnv(const sdk::Config& cfg, std::unique_ptr<Physics> physics)
    : id_(cfg.id()), task_(parse_config(cfg), std::move(physics)) {}

sdk::EnvSpec FetchEnv::spec() const {
  sdk::EnvSpec s;
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> lo(obs::kDim, -inf), hi(obs::kDim, inf);
  // The travel 0 .. 0.05 m, widened by the solver's error at the stops (task.hpp).
  lo[obs::kFingerLeft] = lo[obs::kFingerRight] = -scene::kFingerObsMargin;
  hi[obs::kFingerLeft] = hi[obs::kFingerRight] = scene::kFingerTravel + scene::kFingerObsMargin;
  lo[obs::kGoalDistance] = 0.0;
  lo[obs::kWasLifted] = 0.0, hi[obs::kWasLifted] = 1.0;
  s.observation = sdk::Box(lo, hi, std::vector<std::string>(kObservationNames, kObservationNames + obs::kDim));
  s.action = sdk::Box(std::vector<double>(4, -1.0), std::vector<double>(4, 1.0),
                      std::vector<std::string>(kActionNames, kActionNames + 4));
  s.observation.docs.assign(kObservationDocs, kObservationDocs + obs::kDim);
  s.action.docs.assign(kActionDocs, kActionDocs + 4);
  s.max_episode_steps = task_.config().max_episode_steps;
  s.can_save = s.can_render = true;
  s.initiation = task_.config().initiation_sets;
  s.metric_names.assign(kMetricNames, kMetricNames + kMetricCount);
  for (uint32_t i = 0; i < kSkillCount; ++i) s.skills.push_back({kSkillNames[i], kSkillDescriptions[i]});
  s.predicate_hints = {{"predicates.interval", task_.default_predicates_json()}};
  s.success_metric = "success";
  return s;
}

sdk::StepResult FetchEnv::step(const double* action, double* obs) {
  StepOutcome o = task_.step(action, obs);
  sdk::StepResult r;
  r.reward = o.reward;
  r.terminated = o.terminated;
  return r;
}

}  // namespace hilorl::fetch
