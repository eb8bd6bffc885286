/* env.c_corridor: a 1-D corridor in plain C11, built twice from this one file.
 *  - against the ABI 1.1 headers kept in tests/abi_compat/abi_1_1 (CORRIDOR_ABI_1_1): the
 *    capabilities are spec flags, skill fields, default_predicates_json and table slots, as a
 *    plugin written before ABI 1.2 has them;
 *  - against the current headers: the same capabilities as extensions (get_extension), and the
 *    config read through the host's config service (no JSON parser here). Its "defect" key makes
 *    it break one rule, for the tests of the host's refusals.
 * The position x starts in [-0.5, 0.5]; the action moves it by speed * v. Skills: go_left
 * (done at x < -0.8) and go_right (done at x > 0.8); go_left may start only at x > -0.5 and
 * go_right only at x < 0.5 (the initiation sets). The episode ends when |x| >= 0.9. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hilorl/abi.h"

#define MAX_STEPS 50u
#define MAGIC 0x31524f43u /* "COR1" */

typedef struct corridor {
  double x, speed;
  uint32_t t, running, started;
  char error[256];
  char svg[256];
} corridor;

typedef struct blob {
  uint32_t magic, t;
  uint32_t running, started;
  double x;
} blob;

static const double obs_low[1] = {-1.0}, obs_high[1] = {1.0};
static const char* const obs_names[1] = {"x"};
static const double act_low[1] = {-1.0}, act_high[1] = {1.0};
static const char* const act_names[1] = {"v"};
static const char* const metric_names[2] = {"success", "steps"};
static const hlr_skill_info skills[2] = {{sizeof(hlr_skill_info), "go_left", "Walk to the left end."},
                                         {sizeof(hlr_skill_info), "go_right", "Walk to the right end."}};
static const char* const hint_json =
    "{\"predicates\": [{\"name\": \"x\", \"transform\": \"x\", \"features\": [0], \"edges\": [\"-inf\", -0.5, 0, 0.5, \"inf\"]}]}";

static hlr_status fail(corridor* c, hlr_status st, const char* msg) {
  snprintf(c->error, sizeof c->error, "%s", msg);
  return st;
}

static void destroy(void* self) { free(self); }
static const char* last_error(void* self) { return ((corridor*)self)->error; }

static hlr_status start(corridor* c, uint64_t seed, double lo, double hi, double* obs) {
  /* splitmix64: a different seed gives a different start */
  uint64_t z = seed + 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  z ^= z >> 31;
  c->x = lo + (hi - lo) * (double)(z >> 11) / 9007199254740992.0;
  c->t = 0;
  c->running = 1;
  c->started = 0;
  c->error[0] = '\0';
  obs[0] = c->x;
  return HLR_OK;
}

static hlr_status reset(void* self, uint64_t seed, double* obs) { return start((corridor*)self, seed, -0.5, 0.5, obs); }

static hlr_status step(void* self, const double* action, double* obs, hlr_step_result* out) {
  corridor* c = (corridor*)self;
  double v;
  if (!c->running) return fail(c, HLR_ERR_STATE, "step: before reset or after the episode ended");
  if (!isfinite(action[0])) return fail(c, HLR_ERR_NUMERIC, "step: action[0] (v) is not finite");
  v = action[0] < -1.0 ? -1.0 : action[0] > 1.0 ? 1.0 : action[0];
  c->x += c->speed * v;
  c->x = c->x < -1.0 ? -1.0 : c->x > 1.0 ? 1.0 : c->x;
  c->t++;
  c->started = 1;
  out->reward = fabs(c->x);
  out->terminated = fabs(c->x) >= 0.9 ? 1u : 0u;
  out->truncated = !out->terminated && c->t >= MAX_STEPS ? 1u : 0u;
  if (out->terminated || out->truncated) c->running = 0;
  obs[0] = c->x;
  c->error[0] = '\0';
  return HLR_OK;
}

static hlr_status metrics(void* self, double* out) {
  corridor* c = (corridor*)self;
  out[0] = fabs(c->x) >= 0.9 ? 1.0 : 0.0;
  out[1] = (double)c->t;
  return HLR_OK;
}

static hlr_status skill_reset(void* self, uint32_t skill, uint64_t seed, double* obs) {
  corridor* c = (corridor*)self;
  if (skill >= 2) return fail(c, HLR_ERR_INVALID_ARGUMENT, "skill_reset: skill out of range (2 skills)");
  return skill == 0 ? start(c, seed, -0.4, 0.5, obs) : start(c, seed, -0.5, 0.4, obs);
}

static hlr_status skill_status(void* self, uint32_t skill, double* reward, uint32_t* done) {
  corridor* c = (corridor*)self;
  if (skill >= 2) return fail(c, HLR_ERR_INVALID_ARGUMENT, "skill_status: skill out of range (2 skills)");
  *reward = c->started ? (skill == 0 ? -c->x : c->x) : 0.0;
  *done = c->started && (skill == 0 ? c->x < -0.8 : c->x > 0.8) ? 1u : 0u;
  return HLR_OK;
}

static hlr_status skill_available(void* self, uint32_t* available) {
  corridor* c = (corridor*)self;
  available[0] = c->x > -0.5 ? 1u : 0u;
  available[1] = c->x < 0.5 ? 1u : 0u;
  return HLR_OK;
}

static hlr_status copy_out(const void* data, uint64_t n, void* buffer, uint64_t capacity, uint64_t* size) {
  *size = n;
  if (!buffer || capacity < n) return HLR_ERR_BUFFER_TOO_SMALL;
  memcpy(buffer, data, n);
  return HLR_OK;
}

static hlr_status save_state(void* self, uint8_t* buffer, uint64_t capacity, uint64_t* size) {
  corridor* c = (corridor*)self;
  blob b;
  memset(&b, 0, sizeof b);
  b.magic = MAGIC;
  b.t = c->t;
  b.running = c->running;
  b.started = c->started;
  b.x = c->x;
  return copy_out(&b, sizeof b, buffer, capacity, size);
}

static hlr_status restore_state(void* self, const uint8_t* buffer, uint64_t size) {
  corridor* c = (corridor*)self;
  blob b;
  if (!buffer || size != sizeof b) return fail(c, HLR_ERR_CORRUPT, "restore_state: the blob is not 24 bytes");
  memcpy(&b, buffer, sizeof b);
  if (b.magic != MAGIC || b.running > 1 || b.started > 1 || !(b.x >= -1.0 && b.x <= 1.0))
    return fail(c, HLR_ERR_CORRUPT, "restore_state: not a corridor state");
  c->t = b.t;
  c->running = b.running;
  c->started = b.started;
  c->x = b.x;
  return HLR_OK;
}

static hlr_status render_svg(void* self, char* buffer, uint64_t capacity, uint64_t* size) {
  corridor* c = (corridor*)self;
  int n = snprintf(c->svg, sizeof c->svg,
                   "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"200\" height=\"20\">"
                   "<circle cx=\"%.1f\" cy=\"10\" r=\"5\"/></svg>",
                   100.0 + 100.0 * c->x);
  return copy_out(c->svg, (uint64_t)n + 1, buffer, capacity, size);
}

static hlr_status get_spec(void* self, hlr_env_spec* out) {
  hlr_env_spec s;
  uint32_t n;
  (void)self;
  memset(&s, 0, sizeof s);
  s.struct_size = sizeof s;
  s.observation.struct_size = s.action.struct_size = sizeof(hlr_box);
  s.observation.dim = s.action.dim = 1;
  s.observation.low = obs_low;
  s.observation.high = obs_high;
  s.observation.names = obs_names;
  s.action.low = act_low;
  s.action.high = act_high;
  s.action.names = act_names;
  s.max_episode_steps = MAX_STEPS;
  s.metric_count = 2;
  s.metric_names = metric_names;
  s.success_metric = 0;
#ifdef CORRIDOR_ABI_1_1
  s.flags = HLR_ENV_CAN_SAVE | HLR_ENV_CAN_RENDER | HLR_ENV_HAS_INITIATION;
  s.skill_count = 2;
  s.skills = skills;
  s.default_predicates_json = hint_json;
#endif
  n = out->struct_size && out->struct_size < sizeof s ? out->struct_size : (uint32_t)sizeof s;
  memcpy(out, &s, n);
  out->struct_size = n;
  return HLR_OK;
}

#ifdef CORRIDOR_ABI_1_1

static const hlr_env_api api = {sizeof(hlr_env_api), destroy,    last_error,    get_spec,   reset,
                                step,                metrics,    skill_reset,   skill_status, save_state,
                                restore_state,       render_svg, skill_available};
#define CORRIDOR_ID "env.c_corridor_1_1"
#define CORRIDOR_DEFAULTS "{}"

static hlr_status create(const char* config, const hlr_host* host, void** self, char* error, uint32_t cap) {
  corridor* c;
  *self = NULL;
  (void)config;
  (void)host;
  (void)error;
  (void)cap;
  c = (corridor*)calloc(1, sizeof *c);
  if (!c) return HLR_ERR_INTERNAL;
  c->speed = 0.1;
  *self = c;
  return HLR_OK;
}

#else

static uint32_t skill_count(void* self) {
  (void)self;
  return 2;
}
static hlr_status skill_info(void* self, uint32_t skill, hlr_skill_info* out) {
  uint32_t n;
  if (skill >= 2) return fail((corridor*)self, HLR_ERR_INVALID_ARGUMENT, "skills.info: skill out of range (2 skills)");
  n = out->struct_size && out->struct_size < sizeof skills[0] ? out->struct_size : (uint32_t)sizeof skills[0];
  memcpy(out, &skills[skill], n);
  out->struct_size = n;
  return HLR_OK;
}
static uint32_t hint_count(void* self) {
  (void)self;
  return 1;
}
static hlr_status hint_get(void* self, uint32_t i, hlr_predicate_hint* out) {
  hlr_predicate_hint h;
  uint32_t n;
  if (i >= 1) return fail((corridor*)self, HLR_ERR_INVALID_ARGUMENT, "predicate_hints.get: index out of range (1 hint)");
  h.struct_size = sizeof h;
  h.component = "predicates.interval";
  h.config_json = hint_json;
  n = out->struct_size && out->struct_size < sizeof h ? out->struct_size : (uint32_t)sizeof h;
  memcpy(out, &h, n);
  out->struct_size = n;
  return HLR_OK;
}

static const hlr_env_skills skills_ext = {sizeof(hlr_env_skills), skill_count, skill_info, skill_reset, skill_status};
static const hlr_env_initiation initiation_ext = {sizeof(hlr_env_initiation), skill_available};
static const hlr_env_state state_ext = {sizeof(hlr_env_state), save_state, restore_state};
static const hlr_env_render_svg render_ext = {sizeof(hlr_env_render_svg), render_svg};
static const hlr_env_predicate_hints hints_ext = {sizeof(hlr_env_predicate_hints), hint_count, hint_get};
/* The defects. */
static const hlr_env_state small_state_ext = {sizeof(uint32_t) + sizeof(void*), save_state, NULL};
static const hlr_env_render_svg incomplete_render_ext = {sizeof(hlr_env_render_svg), NULL};

typedef struct corridor12 {
  corridor c;
  char defect[32];
} corridor12;

static const void* get_extension(void* self, const char* id) {
  const char* defect = ((corridor12*)self)->defect;
  if (strcmp(id, HLR_EXT_ENV_SKILLS) == 0) return &skills_ext;
  if (strcmp(id, HLR_EXT_ENV_INITIATION) == 0) return &initiation_ext;
  if (strcmp(id, HLR_EXT_ENV_STATE) == 0) return strcmp(defect, "small_extension") == 0 ? &small_state_ext : &state_ext;
  if (strcmp(id, HLR_EXT_ENV_RENDER_SVG) == 0)
    return strcmp(defect, "incomplete_extension") == 0 ? &incomplete_render_ext : &render_ext;
  if (strcmp(id, HLR_EXT_ENV_PREDICATE_HINTS) == 0) return &hints_ext;
  return NULL;
}

/* defect "both_ways": the 1.1 fields filled beside get_extension (the host ignores them). */
static hlr_status get_spec_12(void* self, hlr_env_spec* out) {
  hlr_status st = get_spec(self, out);
  if (st == HLR_OK && strcmp(((corridor12*)self)->defect, "both_ways") == 0 &&
      out->struct_size >= offsetof(hlr_env_spec, default_predicates_json) + sizeof(const char*)) {
    out->flags = HLR_ENV_CAN_SAVE;
    out->skill_count = 1;
    out->skills = skills;
    out->default_predicates_json = "{\"features\": [0]}";
  }
  return st;
}

static const hlr_env_api api = {sizeof(hlr_env_api), destroy, last_error, get_spec_12, reset, step, metrics,
                                NULL, NULL, NULL, NULL, NULL, NULL, get_extension};
#define CORRIDOR_ID "env.c_corridor"
#define CORRIDOR_DEFAULTS "{\"motion\": {\"speed\": 0.1}, \"defect\": \"\"}"
/* What each key means (ABI 1.2's config_docs_json, a nested key by its path). */
#define CORRIDOR_DOCS "{\"motion.speed\": \"the distance one step moves\", \"defect\": \"a deliberate defect for the tests, \\\"\\\" = none\"}"

/* The config through the host's service: no JSON parser in this plugin. */
static hlr_status create(const char* config, const hlr_host* host, void** self, char* error, uint32_t cap) {
  const hlr_host_config* svc = NULL;
  hlr_config* cfg = NULL;
  corridor12* c;
  const char* defect = "";
  hlr_status st;
  *self = NULL;
  if (host && host->struct_size >= offsetof(hlr_host, get_extension) + sizeof host->get_extension && host->get_extension)
    svc = (const hlr_host_config*)host->get_extension(host->ctx, HLR_EXT_HOST_CONFIG);
  if (!svc) {
    snprintf(error, cap, CORRIDOR_ID ": the host has no " HLR_EXT_HOST_CONFIG);
    return HLR_ERR_UNSUPPORTED;
  }
  if ((st = svc->parse(host->ctx, config, CORRIDOR_DEFAULTS, CORRIDOR_ID, &cfg, error, cap)) != HLR_OK) return st;
  c = (corridor12*)calloc(1, sizeof *c);
  if (!c) {
    svc->release(cfg);
    return HLR_ERR_INTERNAL;
  }
  if ((st = svc->number(cfg, "motion.speed", &c->c.speed)) != HLR_OK || (st = svc->string(cfg, "defect", &defect)) != HLR_OK) {
    snprintf(error, cap, CORRIDOR_ID ": %s", svc->last_error(cfg));
    svc->release(cfg);
    free(c);
    return st;
  }
  if (!(c->c.speed > 0.0 && c->c.speed <= 0.5)) {
    snprintf(error, cap, CORRIDOR_ID ": motion.speed must be in (0, 0.5], got %g", c->c.speed);
    svc->release(cfg);
    free(c);
    return HLR_ERR_INVALID_ARGUMENT;
  }
  snprintf(c->defect, sizeof c->defect, "%s", defect);
  svc->release(cfg);
  *self = c;
  return HLR_OK;
}

#endif

static const hlr_component components[] = {{sizeof(hlr_component), HLR_KIND_ENV, CORRIDOR_ID,
                                            "A 1-D corridor with two skills (a test fixture).", CORRIDOR_DEFAULTS,
                                            create, &api}};
#ifndef CORRIDOR_ABI_1_1
static const char* const corridor_docs[] = {CORRIDOR_DOCS};
#endif

HLR_EXPORT const hlr_plugin hlr_plugin_entry = {sizeof(hlr_plugin), HLR_ABI_VERSION_INIT, "c-corridor", "1.0.0", NULL,
                                                NULL, 1, components
#ifndef CORRIDOR_ABI_1_1
                                                , corridor_docs
#endif
};
