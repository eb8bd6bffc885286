/* hilorl ABI: the policy component (kind HLR_KIND_POLICY): one low-level option, a
 * self-contained learner. The core only routes observations, actions and rewards to it.
 * Threads: one instance is never called concurrently; instances are independent. */
#ifndef HILORL_POLICY_H
#define HILORL_POLICY_H

#include "hilorl/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Flags for save. */
#define HLR_POLICY_SAVE_REPLAY 1u /* include the replay buffer */

typedef struct hlr_policy_stats {
  uint32_t struct_size;
  uint32_t updates;      /* gradient updates done by this call */
  uint64_t total_updates;
  double critic_loss;    /* mean over the call's updates; NaN when none */
  double actor_loss;
  double q_mean;
} hlr_policy_stats;

/* Every function is required unless marked Optional. */
typedef struct hlr_policy_api {
  uint32_t struct_size;
  void (*destroy)(void* self);
  const char* (*last_error)(void* self);
  /* Bind to the spaces and seed the learner; must be called once before anything below.
   * The boxes are copied. */
  hlr_status (*bind)(void* self, const hlr_box* observation, const hlr_box* action, uint64_t seed);
  /* Actions for a batch: obs is batch x obs_dim, action is batch x act_dim, within the action
   * bounds. explore = 0 is deterministic. */
  hlr_status (*act)(void* self, uint32_t batch, const double* obs, uint32_t explore, double* action);
  /* One transition for the learner (copied). */
  hlr_status (*observe)(void* self, const double* obs, const double* action, double reward,
                        const double* next_obs, uint32_t terminated);
  /* Optional (may be NULL): called at the start of each episode (resets exploration noise state). */
  hlr_status (*episode_start)(void* self);
  /* Up to n learning updates (fewer during warm-up); statistics into `out`. */
  hlr_status (*update)(void* self, uint32_t n, hlr_policy_stats* out);
  /* The full learner state in a versioned format (two-call idiom, see env.h). */
  hlr_status (*save)(void* self, uint32_t flags, uint8_t* buffer, uint64_t capacity, uint64_t* size);
  /* Restore from save(); a truncated, corrupted or foreign blob is HLR_ERR_CORRUPT and leaves
   * the instance unchanged. */
  hlr_status (*load)(void* self, const uint8_t* buffer, uint64_t size);
} hlr_policy_api;

#ifdef __cplusplus
}
#endif

#endif
