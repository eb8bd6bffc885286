// A scripted pick-and-place controller for the Fetch observation, bound by feature names.
// Stateless: the phase is read from the observation. Above the cube with the fingers open,
// descend to the cube centre, close, lift above the lift height, carry to the goal.
// Header-only: used by policy.fetch_scripted, the tests and the benchmark.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace hilorl::fetch {

struct ScriptedParams {
  double gain = 15.0;         // action = clip(gain * error in metres)
  double hover = 0.06;        // approach height above the cube centre, m
  double lift_extra = 0.04;   // carry this far above the lift height before heading to the goal
};

struct ScriptedIndex {
  uint32_t grip = 0, object = 0, finger_left = 0, finger_right = 0, finger_left_vel = 0,
           finger_right_vel = 0, goal = 0, lift_height = 0, was_lifted = 0;

  // Indices by feature name; a missing feature is an error that names it.
  static ScriptedIndex bind(const std::vector<std::string>& names) {
    auto find = [&](const char* n) -> uint32_t {
      for (size_t i = 0; i < names.size(); ++i)
        if (names[i] == n) return static_cast<uint32_t>(i);
      throw std::invalid_argument(std::string("observation has no feature '") + n + "'");
    };
    ScriptedIndex ix;
    ix.grip = find("grip_x");
    ix.object = find("object_x");
    ix.finger_left = find("finger_left");
    ix.finger_right = find("finger_right");
    ix.finger_left_vel = find("finger_left_vel");
    ix.finger_right_vel = find("finger_right_vel");
    ix.goal = find("goal_x");
    ix.lift_height = find("lift_height");
    ix.was_lifted = find("was_lifted");
    if (find("grip_y") != ix.grip + 1 || find("grip_z") != ix.grip + 2 || find("object_y") != ix.object + 1 ||
        find("object_z") != ix.object + 2 || find("goal_y") != ix.goal + 1 || find("goal_z") != ix.goal + 2)
      throw std::invalid_argument("observation: x, y, z features of grip / object / goal must be adjacent");
    return ix;
  }
};

// Which part of the controller acts: all of it (the whole task), or one skill of the task's
// four (envs/fetch: approach, grab, lift, reach), each doing only its own part perfectly and
// standing still outside it, so that a planner over the four has to sequence them.
enum class ScriptedPhase { all, approach, grab, lift, reach };

inline const char* phase_name(ScriptedPhase p) {
  switch (p) {
    case ScriptedPhase::approach: return "approach";
    case ScriptedPhase::grab: return "grab";
    case ScriptedPhase::lift: return "lift";
    case ScriptedPhase::reach: return "reach";
    default: return "all";
  }
}

inline ScriptedPhase parse_phase(const std::string& s) {
  for (ScriptedPhase p : {ScriptedPhase::all, ScriptedPhase::approach, ScriptedPhase::grab, ScriptedPhase::lift,
                          ScriptedPhase::reach})
    if (s == phase_name(p)) return p;
  throw std::invalid_argument("unknown phase '" + s + "' (all, approach, grab, lift, reach)");
}

inline void scripted_action(const ScriptedIndex& ix, const ScriptedParams& p, const double* o, double* a,
                            ScriptedPhase phase = ScriptedPhase::all) {
  const double* g = o + ix.grip;
  const double* obj = o + ix.object;
  const double* goal = o + ix.goal;
  const double rel[3] = {obj[0] - g[0], obj[1] - g[1], obj[2] - g[2]};
  const double dl = o[ix.finger_left], dr = o[ix.finger_right];
  const double vl = o[ix.finger_left_vel], vr = o[ix.finger_right_vel];
  const double dist = std::sqrt(rel[0] * rel[0] + rel[1] * rel[1] + rel[2] * rel[2]);
  const double dxy = std::hypot(rel[0], rel[1]);
  auto drive = [&](double tx, double ty, double tz, double grip_cmd) {
    // The gripper moves so that the tracked point (grip or object) goes to the target.
    a[0] = std::clamp(p.gain * tx, -1.0, 1.0);
    a[1] = std::clamp(p.gain * ty, -1.0, 1.0);
    a[2] = std::clamp(p.gain * tz, -1.0, 1.0);
    a[3] = grip_cmd;
  };
  // Outside its part a phase holds the gripper where it is, fingers as they are (a[3] maps to
  // each finger's opening 0.05 (a[3] + 1) / 2).
  auto stand_still = [&] { drive(0, 0, 0, std::clamp(0.5 * (dl + dr) / 0.025 - 1.0, -1.0, 1.0)); };
  const bool fingers_in = dl < 0.045 && dr < 0.045;
  const bool closed_on_nothing = dl < 0.004 && dr < 0.004;
  const bool settled = 0.5 * (vl + vr) > -2e-3;  // not closing faster than 5 cm/s
  const bool on_cube = fingers_in && !closed_on_nothing && dist < 0.03;
  const bool centred = dxy < 0.005 && std::abs(rel[2]) < 0.004;
  switch (phase) {
    case ScriptedPhase::approach:
      // Open and bring the pads level with the cube centre; never close. A held cube is let go
      // in place first (moving would drag it).
      if (fingers_in && dist < 0.03) return drive(0, 0, 0, 1);
      if (dxy < 0.01 && rel[2] < 0.004) {
        if (dl < 0.04 || dr < 0.04) return drive(rel[0], rel[1], 0, 1);  // open fully before descending
        return drive(rel[0], rel[1], rel[2], 1);
      }
      return drive(rel[0], rel[1], rel[2] + p.hover, 1);
    case ScriptedPhase::grab:
      // Around the cube: centre with open fingers, then close and keep squeezing, centred.
      if (on_cube) return drive(rel[0], rel[1], rel[2], -1);
      if (!fingers_in && dist < 0.03) return drive(rel[0], rel[1], rel[2], centred ? -1 : 1);
      return stand_still();
    case ScriptedPhase::lift:
    case ScriptedPhase::reach:
      if (!on_cube) return stand_still();
      if (!settled) return drive(rel[0], rel[1], rel[2], -1);  // still closing: stay centred
      // lift raises the cube above the lift height; reach carries it to the goal, lifting it
      // first as the whole controller does.
      if (phase == ScriptedPhase::lift || o[ix.was_lifted] < 0.5)
        return drive(0, 0, o[ix.lift_height] + p.lift_extra - obj[2], -1);
      return drive(goal[0] - obj[0], goal[1] - obj[1], goal[2] - obj[2], -1);
    case ScriptedPhase::all:
      break;
  }
  if (on_cube && settled) {
    // Holding: lift first, then carry the object to the goal.
    if (o[ix.was_lifted] < 0.5) {
      drive(0, 0, o[ix.lift_height] + p.lift_extra - obj[2], -1);
      return;
    }
    drive(goal[0] - obj[0], goal[1] - obj[1], goal[2] - obj[2], -1);
    return;
  }
  if (on_cube) {
    drive(rel[0], rel[1], rel[2], -1);  // closing: stay centred
    return;
  }
  if (closed_on_nothing) {
    drive(0, 0, p.hover, 1);  // missed: open and back off upwards
    return;
  }
  if (centred) {
    drive(rel[0], rel[1], rel[2], -1);  // at the centre: close
    return;
  }
  if (dxy < 0.01 && rel[2] < 0.0) {
    drive(rel[0], rel[1], rel[2], 1);  // above the cube: descend with open fingers
    return;
  }
  drive(rel[0], rel[1], rel[2] + p.hover, 1);  // go above the cube
}

}  // namespace hilorl::fetch
