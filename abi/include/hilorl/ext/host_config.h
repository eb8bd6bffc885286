/* hilorl ABI 1.2: the host's config service, looked up with hlr_host.get_extension(ctx, id).
 *
 * Typed access to a component's config for plugins written in plain C, so they need no JSON
 * parser: parse the config that create() received once, merged over the component's own
 * default_config_json (as the host does before create, and as create must when called directly
 * with "{}" or a partial config), then read values by key path. Every key of the defaults is
 * then present, and a key the defaults lack is an error that names it.
 *
 * Key paths: object keys separated by '.', array elements by [index]: "lanes", "ego.speed",
 * "weights[2]", "options[0].id". A key is a non-empty run of characters other than '.', '[' and
 * ']' (a key containing them cannot be addressed). Anything else is a malformed path.
 *
 * Errors: every getter returns HLR_OK or HLR_ERR_INVALID_ARGUMENT (a malformed path, a missing
 * key, an index out of range, a value of another type) and then leaves *out unchanged; the
 * handle's last_error names the key path and what was found there, e.g.
 *   "'ego.speed': expected a number, found a string \"fast\"".
 * Threads: parse and release are thread-safe; one handle is never used concurrently; different
 * handles may be used on different threads. */
#ifndef HILORL_EXT_HOST_CONFIG_H
#define HILORL_EXT_HOST_CONFIG_H

#include "hilorl/types.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HLR_EXT_HOST_CONFIG "hilorl.host.config/1"

/* A parsed config document, owned by the host until release. */
typedef struct hlr_config hlr_config;

typedef struct hlr_host_config {
  uint32_t struct_size;
  /* Parse `config_json` (a JSON object, e.g. the config of create()) and merge it over
   * `defaults_json` (the component's default_config_json; NULL = read the document as it is).
   * Invalid JSON, a key the defaults lack and a non-object config are errors that name
   * `component` (its id, used in messages; may be NULL) and the key. On success *out is a new
   * handle; on failure *out is NULL, the status is HLR_ERR_INVALID_ARGUMENT and a message is
   * written to `error` (capacity bytes, NUL-terminated, truncated if needed). `ctx` is
   * hlr_host.ctx. */
  hlr_status (*parse)(void* ctx, const char* config_json, const char* defaults_json, const char* component,
                      hlr_config** out, char* error, uint32_t error_capacity);
  /* Free a handle (NULL is ignored). Every string read from it becomes invalid. */
  void (*release)(hlr_config* config);
  /* The message of the last failed call on this handle; "" if the last call succeeded. Valid
   * until the next call on the handle. */
  const char* (*last_error)(const hlr_config* config);
  /* A JSON number (integer or not). */
  hlr_status (*number)(hlr_config* config, const char* path, double* out);
  /* A JSON number with an integral value within int64 ("3", "1e6"; not "2.5"). */
  hlr_status (*integer)(hlr_config* config, const char* path, int64_t* out);
  /* true / false as 1 / 0. */
  hlr_status (*boolean)(hlr_config* config, const char* path, uint32_t* out);
  /* A JSON string, UTF-8 and NUL-terminated; valid until release. */
  hlr_status (*string)(hlr_config* config, const char* path, const char** out);
  /* The number of elements of an array (index them with "path[i]"). */
  hlr_status (*length)(hlr_config* config, const char* path, uint64_t* out);
} hlr_host_config;

#ifdef __cplusplus
}
#endif

#endif
