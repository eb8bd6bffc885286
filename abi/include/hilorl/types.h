/* hilorl ABI: versions, status codes, spaces and the host's service table.
 *
 * Rules that hold for every header of the ABI:
 *  - Fixed-width types only; no enums as field types (uint32_t constants instead); no C++.
 *  - Every struct that may grow starts with `struct_size` (set by whoever fills it); readers
 *    never read past it, so new fields are only ever appended (minor version bump).
 *  - A struct the caller hands in to be filled (a spec, an info, stats): the caller zeroes it and
 *    sets `struct_size` to the size it was built with; the callee writes the fields both sizes
 *    cover, no byte past the smaller of the two, sets `struct_size` to what it wrote, and leaves
 *    the rest as the caller set it (so an older caller gets the fields it knows, and a newer
 *    caller sees from `struct_size` which of its fields an older plugin did not fill).
 *  - Output buffers are allocated by the caller; nothing is freed across the boundary.
 *  - Function tables: every function pointer is required (non-NULL) unless its comment says
 *    "Optional", and then the comment says when it may be NULL.
 *  - Strings are UTF-8, NUL-terminated. A `const char*` returned by a plugin stays valid for the
 *    lifetime of the object it came from unless the function says otherwise.
 *  - Status codes are int32_t; 0 is success. After a failure, `last_error(self)` returns a message
 *    that names what failed; it stays valid until the next call on that instance. Hosts read it
 *    only right after a failed call: after a successful one it may return "" or an older message
 *    (the C++ helper clears it on success).
 *  - Two-call idiom (buffer, capacity, size): with `buffer` NULL or `capacity` too small, the call
 *    writes the size needed (strings: with the NUL) to *size, writes nothing to `buffer` and
 *    returns HLR_ERR_BUFFER_TOO_SMALL; call again with at least that capacity.
 *  - Threads: discovery (the plugin entry, component tables, create) is thread-safe. One instance
 *    is never called concurrently; different instances may be used on different threads.
 *  - Optional capabilities are extensions (ABI 1.2, as CLAP does it): a table's `get_extension(id)`
 *    returns a const struct for a versioned id such as "hilorl.env.state/1", or NULL when the id is
 *    unknown or the capability absent. Each extension struct starts with `struct_size`; a new
 *    version of an extension gets a new id. The ids and structs are in hilorl/ext/.
 */
#ifndef HILORL_TYPES_H
#define HILORL_TYPES_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HLR_ABI_VERSION_MAJOR 1u
#define HLR_ABI_VERSION_MINOR 2u
#define HLR_ABI_VERSION_PATCH 0u

typedef struct hlr_version {
  uint32_t major; /* a different major is rejected at load */
  uint32_t minor; /* any minor is accepted: fields are only appended */
  uint32_t patch;
} hlr_version;

#define HLR_ABI_VERSION_INIT {HLR_ABI_VERSION_MAJOR, HLR_ABI_VERSION_MINOR, HLR_ABI_VERSION_PATCH}

typedef int32_t hlr_status;
#define HLR_OK 0
#define HLR_ERR_INVALID_ARGUMENT 1 /* a bad value from the caller (config, action size, index) */
#define HLR_ERR_BUFFER_TOO_SMALL 2 /* the two-call idiom: the needed size was written, call again */
#define HLR_ERR_UNSUPPORTED 3      /* an optional capability this component does not have */
#define HLR_ERR_STATE 4            /* called in the wrong lifecycle state (e.g. step before reset) */
#define HLR_ERR_CORRUPT 5          /* a save blob that is truncated, corrupted or foreign */
#define HLR_ERR_NUMERIC 6          /* a NaN or Inf appeared where a finite number is required */
#define HLR_ERR_INTERNAL 7         /* anything else, including a caught exception */

/* Component kinds. */
#define HLR_KIND_ENV 1u
#define HLR_KIND_PREDICATES 2u
#define HLR_KIND_POLICY 3u
#define HLR_KIND_PLANNER 4u

/* A box space: `dim` reals, each within [low[i], high[i]] (which may be +-infinity).
 * All arrays have `dim` entries and belong to the object that handed the box out. */
typedef struct hlr_box {
  uint32_t struct_size;
  uint32_t dim;
  const double* low;
  const double* high;
  const char* const* names; /* one feature name per element; never NULL */
} hlr_box;

/* Log levels for hlr_host.log. */
#define HLR_LOG_DEBUG 0u
#define HLR_LOG_INFO 1u
#define HLR_LOG_WARN 2u
#define HLR_LOG_ERROR 3u

/* Services the host hands to every plugin (SQLite's extension-API pattern), so plugins never
 * link against the core. Owned by the host; valid until the last instance created with it is
 * destroyed. All functions are thread-safe. */
typedef struct hlr_host {
  uint32_t struct_size;
  hlr_version abi;  /* the host's ABI version */
  void* ctx;        /* host data; pass back unchanged */
  /* Log a message. `source` is the component id (may be NULL). Thread-safe. */
  void (*log)(void* ctx, uint32_t level, const char* source, const char* message);
  /* ABI 1.2; present only when struct_size covers it (a 1.0 / 1.1 host has no extensions).
   * A host service by versioned id (HLR_EXT_HOST_*, hilorl/ext/host_config.h), or NULL when the
   * host does not offer it. The struct is owned by the host and valid as long as this table.
   * Thread-safe. */
  const void* (*get_extension)(void* ctx, const char* id);
} hlr_host;

#ifdef __cplusplus
}
#endif

#endif
