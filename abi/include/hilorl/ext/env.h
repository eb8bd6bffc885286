/* hilorl ABI 1.2: the environment's extensions, looked up with hlr_env_api.get_extension(self, id).
 *
 * Every id names its version ("hilorl.env.state/1"); a later, incompatible version of an extension
 * gets a new id, and a plugin may offer several versions side by side. get_extension returns a
 * const struct that starts with struct_size (at least the size written here for version 1) and
 * whose functions are all required: an extension is offered whole or not at all (the host refuses
 * an instance that offers an incomplete one). NULL means the capability is absent.
 * Threads: every function follows the instance's rule (never called concurrently per instance). */
#ifndef HILORL_EXT_ENV_H
#define HILORL_EXT_ENV_H

#include "hilorl/env.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Skills: one low-level option's training task each (shaped reward, done test, start states).
 * The hierarchy needs them; an environment without skills trains only flat. */
#define HLR_EXT_ENV_SKILLS "hilorl.env.skills/1"
typedef struct hlr_env_skills {
  uint32_t struct_size;
  /* The number of skills (at least 1; stable for the instance's lifetime). */
  uint32_t (*count)(void* self);
  /* Describe skill i into `out` (its struct_size set by the caller; no more than that is written).
   * The strings are valid for the instance's lifetime. An index out of range is an error. */
  hlr_status (*info)(void* self, uint32_t skill, hlr_skill_info* out);
  /* Like reset, but the episode starts where skill `skill` begins (e.g. "grab" starts with the
   * open gripper around the cube). Same seed -> same start. An index out of range is an error. */
  hlr_status (*reset)(void* self, uint32_t skill, uint64_t seed, double* obs);
  /* The shaped reward of skill `skill` for the transition of the last step, and whether the skill
   * has achieved its goal (done = 0 / 1). An index out of range is an error. The host calls it
   * only after a step (reset or skills.reset, then step): before the episode's first step there
   * is no transition, and what it returns then is not defined. */
  hlr_status (*status)(void* self, uint32_t skill, double* reward, uint32_t* done);
} hlr_env_skills;

/* Initiation sets (the options framework's I): which skills may start in the current state.
 * Offered only together with hilorl.env.skills/1; without it every skill may start everywhere. */
#define HLR_EXT_ENV_INITIATION "hilorl.env.initiation/1"
typedef struct hlr_env_initiation {
  uint32_t struct_size;
  /* Write one entry per skill: 1 = the skill may start now, 0 = not; at least one is 1. The
   * planner's decision is taken among the available skills only. */
  hlr_status (*available)(void* self, uint32_t* available);
} hlr_env_initiation;

/* Save / restore of the full state (episode bookkeeping included), for checkpoints and replays. */
#define HLR_EXT_ENV_STATE "hilorl.env.state/1"
typedef struct hlr_env_state {
  uint32_t struct_size;
  /* Serialise the state (two-call idiom: with capacity too small, writes the needed size to *size
   * and returns HLR_ERR_BUFFER_TOO_SMALL). */
  hlr_status (*save)(void* self, uint8_t* buffer, uint64_t capacity, uint64_t* size);
  /* Restore a blob from save; an empty, truncated, corrupted or foreign blob is HLR_ERR_CORRUPT. */
  hlr_status (*restore)(void* self, const uint8_t* buffer, uint64_t size);
} hlr_env_state;

/* The current frame as an SVG document (for run reports). */
#define HLR_EXT_ENV_RENDER_SVG "hilorl.env.render-svg/1"
typedef struct hlr_env_render_svg {
  uint32_t struct_size;
  /* Two-call idiom; the size includes the terminating NUL. */
  hlr_status (*render)(void* self, char* buffer, uint64_t capacity, uint64_t* size);
} hlr_env_render_svg;

/* The task's default predicate configuration (the paper's Tables 8 and 9): a list of predicate
 * generators, each a component id and its config. Used where a run's predicates say
 * "config": "env-default" for that component. */
#define HLR_EXT_ENV_PREDICATE_HINTS "hilorl.env.predicate-hints/1"
typedef struct hlr_predicate_hint {
  uint32_t struct_size;
  const char* component;   /* a predicate generator's id, e.g. "predicates.interval" */
  const char* config_json; /* its config, a JSON object */
} hlr_predicate_hint;
typedef struct hlr_env_predicate_hints {
  uint32_t struct_size;
  /* The number of hints (stable for the instance's lifetime). */
  uint32_t (*count)(void* self);
  /* Hint i into `out` (its struct_size set by the caller; no more than that is written). The
   * strings are valid for the instance's lifetime. An index out of range is an error. */
  hlr_status (*get)(void* self, uint32_t i, hlr_predicate_hint* out);
} hlr_env_predicate_hints;

/* What each observation feature and action element means, for people (`hilorl describe`): one
 * line each, e.g. "the car ahead's offset from the ego in 5 m units; none: +40". */
#define HLR_EXT_ENV_SPACE_DOCS "hilorl.env.space-docs/1"
typedef struct hlr_env_space_docs {
  uint32_t struct_size;
  /* observation.dim and action.dim entries, each a string or NULL (undocumented); the arrays and
   * strings belong to the instance and stay valid for its lifetime. */
  const char* const* observation;
  const char* const* action;
} hlr_env_space_docs;

#ifdef __cplusplus
}
#endif

#endif
