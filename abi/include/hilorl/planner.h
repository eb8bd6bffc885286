/* hilorl ABI: the planner component (kind HLR_KIND_PLANNER): a differentiable model from
 * predicate truth values to option logits. The core trains it (PPO) through its parameter and
 * gradient buffers. Threads: one instance is never called concurrently. */
#ifndef HILORL_PLANNER_H
#define HILORL_PLANNER_H

#include "hilorl/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The parameter and gradient buffers, owned by the planner; valid until destroy or load.
 * The core may write parameters (optimiser steps) and zero gradients between calls.
 * A fixed (hand-written) planner reports count 0, and may leave both pointers NULL. */
typedef struct hlr_planner_params {
  uint32_t struct_size;
  uint64_t count;
  double* params;
  double* grads;
} hlr_planner_params;

/* The exploration / annealing schedule state (temperature, noise, dropout). */
typedef struct hlr_planner_schedule {
  uint32_t struct_size;
  double temperature;
  double noise;
  double dropout;
  uint32_t restarts;
} hlr_planner_schedule;

/* Events for schedule(). */
#define HLR_SCHEDULE_EPOCH 0u     /* one training epoch ended; `succeeded` says whether it met its goal */
#define HLR_SCHEDULE_RESTART 1u   /* restart the schedule from its initial values */

/* Every function is required. */
typedef struct hlr_planner_api {
  uint32_t struct_size;
  void (*destroy)(void* self);
  const char* (*last_error)(void* self);
  /* Shape the model: `inputs` predicates in, `options` logits out; initialise from seed.
   * Must be called once before anything below. */
  hlr_status (*bind)(void* self, uint32_t inputs, uint32_t options, uint64_t seed);
  hlr_status (*params)(void* self, hlr_planner_params* out);
  /* Logits for a batch: preds is batch x inputs in [0, 1], logits is batch x options.
   * train = 1 uses the stochastic training model (noise drawn from noise_seed) and keeps what
   * backward needs; train = 0 is the deterministic evaluation model. */
  hlr_status (*forward)(void* self, uint32_t batch, const double* preds, uint32_t train,
                        uint64_t noise_seed, double* logits);
  /* Accumulate d loss / d params into the gradient buffer for the last train forward;
   * dlogits is batch x options. */
  hlr_status (*backward)(void* self, const double* dlogits);
  /* Advance the schedule by one event; the resulting state into `out` (may be NULL). */
  hlr_status (*schedule)(void* self, uint32_t event, uint32_t succeeded, hlr_planner_schedule* out);
  /* The focused input predicates of `option` (indices into the inputs, written to `indices`,
   * up to `capacity`; the total into *count) and a formula over them as text in which input i
   * appears as "p<i>" (two-call idiom on formula_capacity: *formula_size is the size with the
   * NUL). A model with no formula writes "". When `capacity` < *count or formula_capacity <
   * *formula_size the call returns HLR_ERR_BUFFER_TOO_SMALL, having written the first
   * `capacity` indices and no formula; call again with the sizes it reported. */
  hlr_status (*explain)(void* self, uint32_t option, uint32_t* indices, uint32_t capacity,
                        uint32_t* count, char* formula, uint64_t formula_capacity,
                        uint64_t* formula_size);
  /* Full state (parameters, schedule, optimiser-independent), versioned (two-call idiom). */
  hlr_status (*save)(void* self, uint8_t* buffer, uint64_t capacity, uint64_t* size);
  hlr_status (*load)(void* self, const uint8_t* buffer, uint64_t size);
} hlr_planner_api;

#ifdef __cplusplus
}
#endif

#endif
