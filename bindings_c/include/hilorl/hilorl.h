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

/* Load a plugin file, or every .so in a folder. */
HILORL_API hlr_status hilorl_runtime_load_plugin(hilorl_runtime* rt, const char* path);
/* Load HILORL_PLUGIN_PATH, then the installed plugin folder next to libhilorl.so. A file there
 * that does not load (not a plugin, another ABI, a duplicate id) and a folder that does not exist
 * are skipped, each with a warning, and listed by hilorl_runtime_skipped; the rest loads and the
 * call returns HLR_OK. (hilorl_runtime_load_plugin on a bad file is an error.) */
HILORL_API hlr_status hilorl_runtime_load_search_path(hilorl_runtime* rt);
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
} hilorl_component_info; /* strings valid while the runtime lives */

HILORL_API uint32_t hilorl_runtime_component_count(const hilorl_runtime* rt);
HILORL_API hlr_status hilorl_runtime_component(const hilorl_runtime* rt, uint32_t index, hilorl_component_info* out);

/* Create an environment from a component id and a JSON config (NULL or "" = defaults).
 * NULL on failure: the reason is in hilorl_runtime_last_error(rt). */
HILORL_API hilorl_env* hilorl_env_create(hilorl_runtime* rt, const char* id, const char* config_json);
HILORL_API void hilorl_env_destroy(hilorl_env* env);
HILORL_API const char* hilorl_env_last_error(const hilorl_env* env);
/* The environment's spec; pointers inside are valid while the environment lives. Its ABI 1.1
 * capability fields (flags, skill_count, skills, default_predicates_json) are 0 / NULL: the
 * runtime reads an environment's capabilities through its extensions (hilorl/ext/env.h). */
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

#ifdef __cplusplus
}
#endif

#endif
