/* hilorl ABI: the predicate generator (kind HLR_KIND_PREDICATES): observation -> truth values.
 * Several generators stack; their outputs concatenate into the planner's input P0.
 * Threads: one instance is never called concurrently; instances are independent. */
#ifndef HILORL_PREDICATES_H
#define HILORL_PREDICATES_H

#include "hilorl/types.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct hlr_predicate_info {
  uint32_t struct_size;
  const char* id;              /* stable, e.g. "absdiff(x_ego,x_ahead)[5,10)" */
  const char* text;            /* for people, e.g. "|x_ego - x_ahead| in [5, 10)" */
  uint32_t source_count;       /* observation features it reads */
  const uint32_t* sources;
} hlr_predicate_info;

/* Every function is required. */
typedef struct hlr_predicates_api {
  uint32_t struct_size;
  void (*destroy)(void* self);
  const char* (*last_error)(void* self);
  /* Bind to an observation space; must be called once before anything below. Configuration
   * errors that depend on the space (a feature index out of range) are reported here. The box
   * is copied; the caller may free it afterwards. The host calls count, describe and evaluate
   * only after bind has succeeded: what they return before is not defined (a plugin may return
   * 0 / HLR_ERR_STATE), and after a failed bind the host destroys the instance. */
  hlr_status (*bind)(void* self, const hlr_box* observation);
  /* Number of predicates produced (stable after bind; 0 is allowed, the host then refuses the
   * stack if every generator has none). */
  uint32_t (*count)(void* self);
  /* Describe predicate i; the strings are valid for the instance's lifetime. */
  hlr_status (*describe)(void* self, uint32_t i, hlr_predicate_info* out);
  /* Evaluate a batch: obs is batch x observation.dim (row-major), out is batch x count, every
   * value in [0, 1]. */
  hlr_status (*evaluate)(void* self, uint32_t batch, const double* obs, double* out);
} hlr_predicates_api;

#ifdef __cplusplus
}
#endif

#endif
