/* hilorl embedding API: the runtime from C or any language with a C FFI (libhilorl.so).
 *
 * Handles: a runtime owns the loaded plugins; environments (and later trainers) are created from
 * a runtime and must be destroyed before it. Every function that can fail returns an hlr_status
 * (0 = HLR_OK) and leaves a message in the handle's last_error, valid until the next call on
 * that handle.
 * Threads: a runtime may be used from one thread at a time; different handles made from it may
 * be used on different threads, one thread per handle at a time. */
#ifndef HILORL_HILORL_H
#define HILORL_HILORL_H

#include "hilorl/abi.h"

#ifdef __cplusplus
extern "C" {
#endif

#if defined(HILORL_BUILDING_LIBRARY)
#define HILORL_API __attribute__((visibility("default")))
#else
#define HILORL_API
#endif

typedef struct hilorl_runtime hilorl_runtime;
typedef struct hilorl_env hilorl_env;

/* The runtime's version and the ABI it speaks. */
HILORL_API const char* hilorl_version(void);
HILORL_API hlr_version hilorl_abi_version(void);

/* Create an empty runtime (no plugin loaded). NULL only when out of memory. */
HILORL_API hilorl_runtime* hilorl_runtime_create(void);
/* Destroy the runtime; every handle made from it must be destroyed first. NULL is ignored. */
HILORL_API void hilorl_runtime_destroy(hilorl_runtime* rt);
HILORL_API const char* hilorl_runtime_last_error(const hilorl_runtime* rt);
/* The status of the runtime's last failed call, HLR_OK after a success: for the functions that
 * return NULL on failure (hilorl_env_create, hilorl_trainer_create, ...), the status the failure
 * carries (HLR_ERR_INVALID_ARGUMENT for an unknown id or config key, a plugin's own status from
 * its create). */
HILORL_API hlr_status hilorl_runtime_last_status(const hilorl_runtime* rt);

/* Load a plugin file, or every .so in a folder. */
HILORL_API hlr_status hilorl_runtime_load_plugin(hilorl_runtime* rt, const char* path);
/* Load HILORL_PLUGIN_PATH, then the installed plugin folder next to libhilorl.so. A file there
 * that does not load (not a plugin, another ABI, a duplicate id) and a folder that does not exist
 * are skipped, each with a warning, and listed by hilorl_runtime_skipped; the rest loads and the
 * call returns HLR_OK. (hilorl_runtime_load_plugin on a bad file is an error.) */
HILORL_API hlr_status hilorl_runtime_load_search_path(hilorl_runtime* rt);
/* Register components defined in this process, as if a plugin file with this entry had been
 * loaded: the same checks of the descriptor, its init, and then its components are found, created
 * and checked like any plugin's (training uses them through their ids). `name` names the plugin
 * in listings and errors (the file is reported as "in-process:<name>"; a name registered twice is
 * an error). `entry`, its components and whatever their functions use must stay valid until the
 * runtime is destroyed; `deinit` (when set) is called then, or right away when the registration
 * is refused after `init` (a duplicate id), as for a refused file. */
HILORL_API hlr_status hilorl_runtime_register_plugin(hilorl_runtime* rt, const hlr_plugin* entry, const char* name);
/* Run the conformance kit's checks on component `id` inside this process (hilorl-conformance runs
 * a plugin file's checks in child processes; a component a host registered has no file): the
 * checks of predicate generators, policies and planners. options_json (NULL = {}): "seed" (the
 * randomised checks' seed, default 0), "config" (the component's config), "env" and "env_config"
 * (the environment whose observation space the component is bound to; default: a synthetic box,
 * then the search path's environments). The report is in hilorl_runtime_result_json:
 * {"ok": bool, "results": [{"check", "status", "reason"}, ...]}; HLR_OK when the checks ran, whatever
 * their outcome. A crash or hang inside the component ends or stops the host. */
HILORL_API hlr_status hilorl_runtime_check_component(hilorl_runtime* rt, const char* id, const char* options_json);
/* The JSON result of the runtime's last call that has one; valid until the next call. */
HILORL_API const char* hilorl_runtime_result_json(const hilorl_runtime* rt);
HILORL_API uint32_t hilorl_runtime_skipped_count(const hilorl_runtime* rt);
/* The index-th skipped path and why; both strings valid while the runtime lives. */
HILORL_API hlr_status hilorl_runtime_skipped(const hilorl_runtime* rt, uint32_t index, const char** path,
                                             const char** reason);

/* The runtime checks what plugins return (finite, in-bounds observations and rewards, predicates
 * in [0, 1], finite actions and logits; a violation is an error naming the component, the call,
 * the episode and step). On by default; 0 turns them off for the whole process (benchmarks). */
HILORL_API void hilorl_set_output_checks(uint32_t on);

typedef struct hilorl_component_info {
  uint32_t struct_size;
  uint32_t kind;           /* HLR_KIND_* */
  const char* id;
  const char* description;
  const char* file;        /* the plugin file */
  const char* plugin_version;
  /* Since 0.2 (present when struct_size covers them): */
  const char* default_config_json; /* every config key with its default, a JSON object */
  const char* config_docs_json;    /* what each key means, a JSON object ("{}" when undocumented) */
} hilorl_component_info; /* strings valid while the runtime lives */

HILORL_API uint32_t hilorl_runtime_component_count(const hilorl_runtime* rt);
/* `out->struct_size` is set by the caller; no more than that is written (an older caller gets the
 * fields it knows). */
HILORL_API hlr_status hilorl_runtime_component(const hilorl_runtime* rt, uint32_t index, hilorl_component_info* out);
/* The same by component id; an unknown id is HLR_ERR_INVALID_ARGUMENT naming the loaded ids. */
HILORL_API hlr_status hilorl_runtime_find_component(const hilorl_runtime* rt, const char* id, hilorl_component_info* out);

/* Create an environment from a component id and a JSON config (NULL or "" = defaults).
 * NULL on failure: the reason is in hilorl_runtime_last_error(rt). */
HILORL_API hilorl_env* hilorl_env_create(hilorl_runtime* rt, const char* id, const char* config_json);
HILORL_API void hilorl_env_destroy(hilorl_env* env);
HILORL_API const char* hilorl_env_last_error(const hilorl_env* env);
/* The environment's spec; pointers inside are valid while the environment lives. Its ABI 1.1
 * capability fields (flags, skill_count, skills, default_predicates_json) are 0 / NULL: the
 * runtime reads an environment's capabilities through its extensions (hilorl/ext/env.h); ask
 * hilorl_env_capabilities, hilorl_env_skill_count / hilorl_env_skill and
 * hilorl_env_predicate_hint below. The accessors below need no ABI struct at all. */
HILORL_API const hlr_env_spec* hilorl_env_spec(const hilorl_env* env);
HILORL_API uint32_t hilorl_env_observation_dim(const hilorl_env* env);
HILORL_API uint32_t hilorl_env_action_dim(const hilorl_env* env);
/* obs: observation_dim doubles. */
HILORL_API hlr_status hilorl_env_reset(hilorl_env* env, uint64_t seed, double* obs);
/* action: action_dim doubles; obs: observation_dim doubles; any of reward, terminated,
 * truncated may be NULL. */
HILORL_API hlr_status hilorl_env_step(hilorl_env* env, const double* action, double* obs, double* reward,
                                      uint32_t* terminated, uint32_t* truncated);
/* out: spec->metric_count doubles. */
HILORL_API hlr_status hilorl_env_metrics(hilorl_env* env, double* out);

/* The environment's resolved config (every key, defaults filled in), JSON; valid while it lives. */
HILORL_API const char* hilorl_env_config(const hilorl_env* env);

/* Spaces without the ABI structs: `space` is HILORL_SPACE_OBSERVATION or HILORL_SPACE_ACTION. */
#define HILORL_SPACE_OBSERVATION 0u
#define HILORL_SPACE_ACTION 1u
/* The element count of a space (0 for an unknown space or a NULL env). */
HILORL_API uint32_t hilorl_env_space_dim(const hilorl_env* env, uint32_t space);
/* Copy the bounds into low and high, `len` doubles each (len must be the space's dim; either
 * pointer may be NULL). Bounds may be +-infinity. */
HILORL_API hlr_status hilorl_env_space_bounds(hilorl_env* env, uint32_t space, double* low, double* high, uint32_t len);
/* Element `index`'s feature name and what it means ("" when undocumented); NULL when space or
 * index is out of range. Valid while the environment lives. */
HILORL_API const char* hilorl_env_space_name(const hilorl_env* env, uint32_t space, uint32_t index);
HILORL_API const char* hilorl_env_space_doc(const hilorl_env* env, uint32_t space, uint32_t index);
/* What the environment can do beyond reset / step: HILORL_ENV_* bits. */
#define HILORL_ENV_CAN_RENDER 1u     /* hilorl_env_render_svg works */
#define HILORL_ENV_CAN_SAVE 2u       /* hilorl_env_save / hilorl_env_restore work */
#define HILORL_ENV_HAS_SKILLS 4u     /* hilorl_env_skill_count > 0: the hierarchy can train on it */
#define HILORL_ENV_HAS_INITIATION 8u /* its skills declare where each may start */
HILORL_API uint32_t hilorl_env_capabilities(const hilorl_env* env);
/* Episodes are truncated at this step. */
HILORL_API uint32_t hilorl_env_max_episode_steps(const hilorl_env* env);
HILORL_API uint32_t hilorl_env_metric_count(const hilorl_env* env);
/* Metric `index`'s name (NULL when out of range); the success metric's index or UINT32_MAX. */
HILORL_API const char* hilorl_env_metric_name(const hilorl_env* env, uint32_t index);
HILORL_API uint32_t hilorl_env_success_metric(const hilorl_env* env);

/* Reset and step with the buffers' lengths, so a wrong size is an error naming it instead of a
 * read or write past the end. With HILORL_RESET_UNSEEDED in `flags`, `seed` is ignored and the
 * episode's seed is the next of the environment's own stream: seeded by the last seeded reset
 * (so reset(s), reset(), reset() is the same three episodes every time), from the system's
 * entropy before the first one. hilorl_env_episode_seed says which seed an episode used. */
#define HILORL_RESET_UNSEEDED 1u
HILORL_API hlr_status hilorl_env_reset_ex(hilorl_env* env, uint32_t flags, uint64_t seed, double* obs, uint32_t obs_len);
HILORL_API uint64_t hilorl_env_episode_seed(const hilorl_env* env);
/* As hilorl_env_step; action_len and obs_len must be the spaces' dims. A NaN or infinite action
 * is HLR_ERR_NUMERIC naming the element (the state is unchanged); stepping an ended episode is
 * HLR_ERR_STATE. */
HILORL_API hlr_status hilorl_env_step_ex(hilorl_env* env, const double* action, uint32_t action_len, double* obs,
                                         uint32_t obs_len, double* reward, uint32_t* terminated, uint32_t* truncated);
/* out: `len` doubles, len = hilorl_env_metric_count. */
HILORL_API hlr_status hilorl_env_metrics_ex(hilorl_env* env, double* out, uint32_t len);

/* Skills (the low-level options' tasks): name and description of skill `index`, valid while the
 * environment lives; an index out of range is HLR_ERR_INVALID_ARGUMENT. */
HILORL_API uint32_t hilorl_env_skill_count(const hilorl_env* env);
HILORL_API hlr_status hilorl_env_skill(hilorl_env* env, uint32_t index, const char** name, const char** description);

/* The current frame as an SVG document (two-call idiom: with `buffer` NULL or `capacity` too
 * small, the size needed, with the NUL, goes to *size and the call returns
 * HLR_ERR_BUFFER_TOO_SMALL). An environment that cannot render: HLR_ERR_UNSUPPORTED. */
HILORL_API hlr_status hilorl_env_render_svg(hilorl_env* env, char* buffer, uint64_t capacity, uint64_t* size);
/* Save the full state (two-call idiom, bytes) and restore it into this or another instance of
 * the same environment and config; HLR_ERR_UNSUPPORTED when it cannot save, HLR_ERR_CORRUPT for a
 * blob it did not write. The episode seed and the unseeded stream are part of the state. */
HILORL_API hlr_status hilorl_env_save(hilorl_env* env, uint8_t* buffer, uint64_t capacity, uint64_t* size);
HILORL_API hlr_status hilorl_env_restore(hilorl_env* env, const uint8_t* buffer, uint64_t size);

/* The environment's default predicate generators (the task's predicate hints): component id and
 * config JSON of hint `index`, valid while the environment lives. */
HILORL_API uint32_t hilorl_env_predicate_hint_count(const hilorl_env* env);
HILORL_API hlr_status hilorl_env_predicate_hint(hilorl_env* env, uint32_t index, const char** component,
                                                const char** config_json);

/* ---- Predicate generators ---------------------------------------------------------------- */

typedef struct hilorl_predicates hilorl_predicates;
/* A predicate generator bound to env's observation space; config_json NULL or "" = defaults,
 * "env-default" = the environment's hint for this component. NULL on failure (reason and status
 * in the runtime). The environment may be destroyed afterwards. */
HILORL_API hilorl_predicates* hilorl_predicates_create(hilorl_runtime* rt, const char* id, const char* config_json,
                                                       const hilorl_env* env);
HILORL_API void hilorl_predicates_destroy(hilorl_predicates* p);
HILORL_API const char* hilorl_predicates_last_error(const hilorl_predicates* p);
HILORL_API uint32_t hilorl_predicates_count(const hilorl_predicates* p);
/* Predicate `index`'s id and text, valid while the generator lives. */
HILORL_API hlr_status hilorl_predicates_describe(hilorl_predicates* p, uint32_t index, const char** id, const char** text);
/* obs: batch x observation dim doubles (obs_len of them), out: batch x count (out_len). */
HILORL_API hlr_status hilorl_predicates_evaluate(hilorl_predicates* p, uint32_t batch, const double* obs, uint64_t obs_len,
                                                 double* out, uint64_t out_len);

/* ---- Training, evaluation and synthesis ------------------------------------------------- */

typedef struct hilorl_trainer hilorl_trainer;

/* Flags for hilorl_trainer_create. */
#define HILORL_TRAIN_NO_JOINT 1u /* stop after planner training (HiLoRL*) */
#define HILORL_TRAIN_FLAT 2u     /* the flat baseline instead of the hierarchy */
#define HILORL_TRAIN_RESUME 4u   /* continue from out_dir's checkpoint */

/* Called after every training epoch (on the thread that called hilorl_trainer_run). */
typedef void (*hilorl_progress_fn)(void* user, const char* stage, uint32_t epoch, uint32_t epochs,
                                   uint64_t env_steps, double success);

/* A trainer for a new run: env_id selects the embedded preset (NULL = the config's env),
 * config_json overrides keys (NULL or "" = none; unknown keys are errors), out_dir is the run
 * directory. NULL on failure (reason in hilorl_runtime_last_error). */
HILORL_API hilorl_trainer* hilorl_trainer_create(hilorl_runtime* rt, const char* env_id, const char* config_json,
                                                 const char* out_dir, uint32_t flags);
/* A trainer over a finished (or checkpointed) run directory, for evaluation and synthesis. */
HILORL_API hilorl_trainer* hilorl_trainer_open(hilorl_runtime* rt, const char* run_dir);
HILORL_API void hilorl_trainer_destroy(hilorl_trainer* t);
HILORL_API const char* hilorl_trainer_last_error(const hilorl_trainer* t);
HILORL_API hlr_status hilorl_trainer_set_progress(hilorl_trainer* t, hilorl_progress_fn fn, void* user);
/* Run the remaining stages and the final evaluation. The evaluation is then in
 * hilorl_trainer_result_json. */
HILORL_API hlr_status hilorl_trainer_run(hilorl_trainer* t);
/* Evaluate over `episodes` seeded episodes (deterministic decisions). */
HILORL_API hlr_status hilorl_trainer_evaluate(hilorl_trainer* t, uint32_t episodes);
/* Synthesise the automaton from `traces` traces, replay it over `replay_episodes`, and write
 * the files into out_dir (NULL = <run>/automaton). */
HILORL_API hlr_status hilorl_trainer_synthesise(hilorl_trainer* t, uint32_t traces, uint32_t replay_episodes,
                                                const char* out_dir);
/* The JSON result of the last run / evaluate / synthesise call; valid until the next call. */
HILORL_API const char* hilorl_trainer_result_json(const hilorl_trainer* t);
/* The status of the trainer's last call (HLR_OK after a success). */
HILORL_API hlr_status hilorl_trainer_last_status(const hilorl_trainer* t);
/* The run's resolved config (JSON) and its directory; valid while the trainer lives. */
HILORL_API const char* hilorl_trainer_config_json(const hilorl_trainer* t);
HILORL_API const char* hilorl_trainer_out_dir(const hilorl_trainer* t);
/* Stop a running hilorl_trainer_run at the next episode, keeping the last checkpoint (the run
 * then fails with HLR_ERR_STATE and "interrupted"); callable from any thread, e.g. a progress
 * callback. */
HILORL_API void hilorl_trainer_interrupt(hilorl_trainer* t);
/* Write <run>/report.html (learning curves, evaluation, automaton, `frames` rendered frames of one
 * evaluation episode); the result JSON is {"report": path}. */
HILORL_API hlr_status hilorl_trainer_report(hilorl_trainer* t, uint32_t frames);

#ifdef __cplusplus
}
#endif

#endif
