/* hilorl ABI: the plugin entry. A plugin library exports exactly one symbol:
 *
 *     HLR_EXPORT const hlr_plugin hlr_plugin_entry = { ... };
 *
 * listing its components. The host checks `abi.major` against its own before touching anything
 * else. Threads: everything here is thread-safe; `init` / `deinit` are called by the host under
 * its own lock, init once per load (it may be called again after deinit). */
#ifndef HILORL_PLUGIN_H
#define HILORL_PLUGIN_H

#include "hilorl/types.h"
#include "hilorl/env.h"
#include "hilorl/predicates.h"
#include "hilorl/policy.h"
#include "hilorl/planner.h"
#include "hilorl/ext/env.h"
#include "hilorl/ext/host_config.h"

#ifdef __cplusplus
extern "C" {
#endif

#if defined(_WIN32)
#define HLR_EXPORT __declspec(dllexport)
#else
#define HLR_EXPORT __attribute__((visibility("default")))
#endif

/* Create an instance from a JSON object (never NULL; "{}" for defaults) and the host's services.
 * On success *self is set; the instance's function table is the component's `api`. On failure,
 * a message naming the problem (for example the unknown config key) is written to `error`
 * (capacity bytes, NUL-terminated, truncated if needed) and *self is left NULL.
 * Thread-safe. */
typedef hlr_status (*hlr_create_fn)(const char* config_json, const hlr_host* host, void** self,
                                    char* error, uint32_t error_capacity);

typedef struct hlr_component {
  uint32_t struct_size;
  uint32_t kind;             /* HLR_KIND_* */
  const char* id;            /* stable, unique across plugins, printable ASCII without spaces:
                              * "env.highway", "policy.ddpg" */
  const char* description;   /* one sentence (UTF-8, as every string here) */
  /* Every config key with its default value, as a JSON object (the resolved config of an
   * instance created from "{}"). */
  const char* default_config_json;
  hlr_create_fn create;      /* required */
  /* Required: the function table for instances: const hlr_env_api*, const hlr_predicates_api*,
   * const hlr_policy_api* or const hlr_planner_api*, according to `kind`. */
  const void* api;
} hlr_component;  /* never grows: plugins hand out arrays of it */

typedef struct hlr_plugin {
  uint32_t struct_size;
  hlr_version abi;           /* HLR_ABI_VERSION_INIT at build time */
  const char* name;          /* e.g. "hilorl-highway" */
  const char* version;       /* the plugin's own version, e.g. "0.1.0" */
  /* Optional (may be NULL): called after load, before any create; non-zero refuses the load. */
  hlr_status (*init)(const hlr_host* host);
  /* Optional (may be NULL): called before unload, after every instance is destroyed. */
  void (*deinit)(void);
  uint32_t component_count;
  const hlr_component* components;
  /* Optional (NULL; ABI 1.2, read only when struct_size covers it): what each component's config
   * keys mean. component_count entries, parallel to `components`, each NULL or a JSON object from
   * key paths of that component's default_config_json ("a.b" for a key of a nested object) to one
   * line of text. `hilorl describe` shows them; the host refuses a key the defaults lack. */
  const char* const* config_docs;
} hlr_plugin;

#define HLR_PLUGIN_ENTRY_SYMBOL "hlr_plugin_entry"

#ifdef __cplusplus
}
#endif

#endif
