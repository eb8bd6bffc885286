/* Plugins that break the contract on purpose, written in plain C so that no helper library checks
 * them first: the runtime itself must catch each fault and name it.
 *
 * env.faulty: a point on [0, 1] moved by the action in [-1, 1] (0.1 per step); skill "go_right"
 * is done at x >= 0.9. Config {"fault": F, "at_step": N}: from step N on, F happens in step:
 *   "none", "nan_obs", "oob_obs" (x = 1.5), "nan_reward", "segv", "hang", "abort".
 * predicates.faulty: one predicate, x > 0.5. Config {"fault": F}: "none", "above_one" (1.5),
 *   "nan", "bad_source" (describes itself as reading feature 7). */
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "hilorl/abi.h"

enum fault { F_NONE, F_NAN_OBS, F_OOB_OBS, F_NAN_REWARD, F_SEGV, F_HANG, F_ABORT, F_ABOVE_ONE, F_NAN, F_BAD_SOURCE };

static const char* const fault_names[] = {"none", "nan_obs", "oob_obs", "nan_reward", "segv", "hang",
                                          "abort", "above_one", "nan", "bad_source"};

/* The config is the runtime's resolved JSON ({"at_step": N, "fault": "F"}): read it with strstr. */
static int parse_fault(const char* config) {
  const char* f = config ? strstr(config, "\"fault\":\"") : NULL;
  if (!f) return -1;
  f += strlen("\"fault\":\"");
  for (int i = 0; i < (int)(sizeof fault_names / sizeof fault_names[0]); ++i) {
    size_t n = strlen(fault_names[i]);
    if (strncmp(f, fault_names[i], n) == 0 && f[n] == '"') return i;
  }
  return -1;
}

static long parse_at_step(const char* config) {
  const char* s = config ? strstr(config, "\"at_step\":") : NULL;
  return s ? strtol(s + strlen("\"at_step\":"), NULL, 10) : 0;
}

/* ---- env.faulty ---------------------------------------------------------------------------- */

typedef struct env_self {
  int fault;
  long at_step, step;
  double x;
  char error[128];
} env_self;

static const double obs_low[1] = {0.0}, obs_high[1] = {1.0}, act_low[1] = {-1.0}, act_high[1] = {1.0};
static const char* const obs_names[1] = {"x"};
static const char* const act_names[1] = {"dx"};
static const char* const metric_names[1] = {"success"};
static const hlr_skill_info skills[1] = {{sizeof(hlr_skill_info), "go_right", "Move right to x >= 0.9."}};

static void env_destroy(void* self) { free(self); }
static const char* env_last_error(void* self) { return ((env_self*)self)->error; }

static hlr_status env_get_spec(void* self, hlr_env_spec* out) {
  (void)self;
  hlr_env_spec s;
  memset(&s, 0, sizeof s);
  s.struct_size = sizeof s;
  s.observation = (hlr_box){sizeof(hlr_box), 1, obs_low, obs_high, obs_names};
  s.action = (hlr_box){sizeof(hlr_box), 1, act_low, act_high, act_names};
  s.max_episode_steps = 30;
  s.metric_count = 1;
  s.metric_names = metric_names;
  s.skill_count = 1;
  s.skills = skills;
  s.default_predicates_json = NULL;
  s.success_metric = 0;
  *out = s;
  return HLR_OK;
}

static hlr_status env_reset(void* self, uint64_t seed, double* obs) {
  env_self* e = (env_self*)self;
  e->x = (double)(seed % 5) * 0.1;
  e->step = 0;
  obs[0] = e->x;
  return HLR_OK;
}

static hlr_status env_step(void* self, const double* action, double* obs, hlr_step_result* out) {
  env_self* e = (env_self*)self;
  double a = action[0] < -1 ? -1 : action[0] > 1 ? 1 : action[0];
  e->x += 0.1 * a;
  if (e->x < 0) e->x = 0;
  if (e->x > 1) e->x = 1;
  ++e->step;
  obs[0] = e->x;
  out->reward = e->x >= 0.9 ? 1.0 : 0.0;
  out->terminated = e->x >= 0.9;
  out->truncated = e->step >= 30;
  if (e->step >= e->at_step) {
    volatile int* nowhere = NULL;
    switch (e->fault) {
      case F_NAN_OBS: obs[0] = NAN; break;
      case F_OOB_OBS: obs[0] = 1.5; break;
      case F_NAN_REWARD: out->reward = NAN; break;
      case F_SEGV: *nowhere = 1; break;
      case F_HANG: for (;;) pause(); break;
      case F_ABORT: abort();
      default: break;
    }
  }
  return HLR_OK;
}

static hlr_status env_metrics(void* self, double* out) {
  out[0] = ((env_self*)self)->x >= 0.9;
  return HLR_OK;
}

static hlr_status env_skill_reset(void* self, uint32_t skill, uint64_t seed, double* obs) {
  (void)skill;
  return env_reset(self, seed, obs);
}

static hlr_status env_skill_status(void* self, uint32_t skill, double* reward, uint32_t* done) {
  (void)skill;
  env_self* e = (env_self*)self;
  *reward = e->x;
  *done = e->x >= 0.9;
  return HLR_OK;
}

static const hlr_env_api env_api = {sizeof(hlr_env_api), env_destroy, env_last_error, env_get_spec, env_reset,
                                    env_step, env_metrics, env_skill_reset, env_skill_status, NULL, NULL, NULL, NULL,
                                    NULL};  /* no get_extension: the ABI 1.1 way */

static hlr_status env_create(const char* config, const hlr_host* host, void** self, char* error, uint32_t cap) {
  (void)host;
  int f = parse_fault(config);
  if (f < 0 || f > F_ABORT) {
    snprintf(error, cap, "env.faulty: unknown fault in %s", config ? config : "(null)");
    return HLR_ERR_INVALID_ARGUMENT;
  }
  env_self* e = (env_self*)calloc(1, sizeof(env_self));
  if (!e) return HLR_ERR_INTERNAL;
  e->fault = f;
  e->at_step = parse_at_step(config);
  *self = e;
  return HLR_OK;
}

/* ---- predicates.faulty --------------------------------------------------------------------- */

typedef struct pred_self {
  int fault;
  char error[128];
} pred_self;

static void pred_destroy(void* self) { free(self); }
static const char* pred_last_error(void* self) { return ((pred_self*)self)->error; }
static hlr_status pred_bind(void* self, const hlr_box* obs) {
  (void)self;
  (void)obs;
  return HLR_OK;
}
static uint32_t pred_count(void* self) {
  (void)self;
  return 1;
}
static hlr_status pred_describe(void* self, uint32_t i, hlr_predicate_info* out) {
  static const uint32_t good[1] = {0}, bad[1] = {7};
  (void)i;
  out->id = "x>0.5";
  out->text = "x > 0.5";
  out->source_count = 1;
  out->sources = ((pred_self*)self)->fault == F_BAD_SOURCE ? bad : good;
  return HLR_OK;
}
static hlr_status pred_evaluate(void* self, uint32_t batch, const double* obs, double* out) {
  int f = ((pred_self*)self)->fault;
  for (uint32_t k = 0; k < batch; ++k)
    out[k] = f == F_ABOVE_ONE ? 1.5 : f == F_NAN ? NAN : obs[k] > 0.5 ? 1.0 : 0.0;
  return HLR_OK;
}

static const hlr_predicates_api pred_api = {sizeof(hlr_predicates_api), pred_destroy, pred_last_error, pred_bind,
                                            pred_count, pred_describe, pred_evaluate};

static hlr_status pred_create(const char* config, const hlr_host* host, void** self, char* error, uint32_t cap) {
  (void)host;
  int f = parse_fault(config);
  if (f != F_NONE && f < F_ABOVE_ONE) {
    snprintf(error, cap, "predicates.faulty: unknown fault in %s", config ? config : "(null)");
    return HLR_ERR_INVALID_ARGUMENT;
  }
  pred_self* p = (pred_self*)calloc(1, sizeof(pred_self));
  if (!p) return HLR_ERR_INTERNAL;
  p->fault = f;
  *self = p;
  return HLR_OK;
}

static const hlr_component components[] = {
    {sizeof(hlr_component), HLR_KIND_ENV, "env.faulty", "A 1-D corridor that breaks the env contract on request.",
     "{\"fault\": \"none\", \"at_step\": 3}", env_create, &env_api},
    {sizeof(hlr_component), HLR_KIND_PREDICATES, "predicates.faulty",
     "One predicate (x > 0.5) that breaks the predicate contract on request.", "{\"fault\": \"none\"}", pred_create,
     &pred_api}};

HLR_EXPORT const hlr_plugin hlr_plugin_entry = {sizeof(hlr_plugin), HLR_ABI_VERSION_INIT, "faulty", "1.0.0", NULL,
                                                NULL, 2, components, NULL};
