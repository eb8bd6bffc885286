/* hilorl ABI: the environment component (kind HLR_KIND_ENV).
 * Threads: one instance is never called concurrently; instances are independent. */
#ifndef HILORL_ENV_H
#define HILORL_ENV_H

#include "hilorl/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Capability flags in hlr_env_spec.flags. */
#define HLR_ENV_CAN_SAVE 1u   /* save_state / restore_state work */
#define HLR_ENV_CAN_RENDER 2u /* render_svg works */
#define HLR_ENV_HAS_INITIATION 4u /* skill_available declares where each skill may start (ABI 1.1) */

/* A skill: one low-level option's training task (shaped reward, done test, start states). */
typedef struct hlr_skill_info {
  uint32_t struct_size;
  const char* name;        /* e.g. "merge_left"; names the option in the planner and automaton */
  const char* description; /* one sentence */
} hlr_skill_info;

/* What the environment is. Every pointer belongs to the instance and is valid until destroy. */
typedef struct hlr_env_spec {
  uint32_t struct_size;
  hlr_box observation;
  hlr_box action;              /* actions are clipped to these bounds by the environment */
  uint32_t max_episode_steps;  /* truncated is set at this step */
  uint32_t flags;              /* HLR_ENV_* */
  uint32_t metric_count;
  const char* const* metric_names; /* e.g. "success", "crashed", "speed" */
  uint32_t skill_count;
  const hlr_skill_info* skills;
  /* The default predicate configuration of the task (JSON for predicates.interval), or NULL. */
  const char* default_predicates_json;
  /* Index of the metric that means "the task succeeded" (1.0 = yes), or UINT32_MAX. */
  uint32_t success_metric;
} hlr_env_spec;

/* The result of one step. Filled by the environment. */
typedef struct hlr_step_result {
  uint32_t struct_size;
  uint32_t terminated; /* 1 = the MDP ended (crash, success) */
  uint32_t truncated;  /* 1 = an outside limit ended the episode (max_episode_steps) */
  double reward;
} hlr_step_result;

/* Every function is required unless marked Optional. */
typedef struct hlr_env_api {
  uint32_t struct_size;
  /* Destroy the instance. Never fails. */
  void (*destroy)(void* self);
  /* The message of the last failed call on this instance; "" if none. Valid until the next call. */
  const char* (*last_error)(void* self);
  /* Fill `out` (its struct_size set by the caller). Valid for the instance's lifetime. */
  hlr_status (*get_spec)(void* self, hlr_env_spec* out);
  /* Start an episode. Same seed -> same episode. `obs` has observation.dim entries. */
  hlr_status (*reset)(void* self, uint64_t seed, double* obs);
  /* Advance one step. `action` has action.dim entries; values outside the bounds are clipped;
   * a NaN or Inf action is rejected with HLR_ERR_NUMERIC and the state is left unchanged.
   * Calling step after the episode ended is HLR_ERR_STATE. */
  hlr_status (*step)(void* self, const double* action, double* obs, hlr_step_result* out);
  /* The metrics of the current episode so far (metric_count entries). */
  hlr_status (*metrics)(void* self, double* out);
  /* Skill start states: like reset, but the episode starts where skill `skill` begins
   * (e.g. "grab" starts with the open gripper around the cube). Required even with no skills
   * (then every index is out of range: an error). */
  hlr_status (*skill_reset)(void* self, uint32_t skill, uint64_t seed, double* obs);
  /* Skill reward and done test for the transition of the last step (shaped reward of skill
   * `skill`, and whether the skill has achieved its goal). */
  hlr_status (*skill_status)(void* self, uint32_t skill, double* reward, uint32_t* done);
  /* Optional (HLR_ENV_CAN_SAVE): serialise the full state (two-call idiom: with size too small,
   * writes the needed size to *size and returns HLR_ERR_BUFFER_TOO_SMALL), and restore it.
   * Both may be NULL when the spec does not declare HLR_ENV_CAN_SAVE; with the flag both are
   * required (the host refuses an environment that declares it without them). */
  hlr_status (*save_state)(void* self, uint8_t* buffer, uint64_t capacity, uint64_t* size);
  hlr_status (*restore_state)(void* self, const uint8_t* buffer, uint64_t size);
  /* Optional (HLR_ENV_CAN_RENDER): the current frame as an SVG document (two-call idiom). May be
   * NULL when the spec does not declare HLR_ENV_CAN_RENDER; required with it. */
  hlr_status (*render_svg)(void* self, char* buffer, uint64_t capacity, uint64_t* size);
  /* Optional (HLR_ENV_HAS_INITIATION; ABI 1.1, read only when struct_size covers it): the skills'
   * initiation sets in the current state (the options framework's I). Writes skill_count entries,
   * 1 = the skill may start now, 0 = not; at least one is 1. The planner's decision is taken
   * among the available skills only. Without the flag every skill is available everywhere and
   * this may be NULL; with it, it is required. */
  hlr_status (*skill_available)(void* self, uint32_t* available);
} hlr_env_api;

#ifdef __cplusplus
}
#endif

#endif
