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
/* Load HILORL_PLUGIN_PATH, then the installed plugin folder next to libhilorl.so. */
HILORL_API hlr_status hilorl_runtime_load_search_path(hilorl_runtime* rt);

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
/* The environment's spec; pointers inside are valid while the environment lives. */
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

#ifdef __cplusplus
}
#endif

#endif
