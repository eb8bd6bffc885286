/* env.point_broken: a small, correct environment written in plain C (no helper, so nothing
 * enforces the contract for it), compiled once per BROKEN_* define into a plugin with exactly
 * one defect. The kit must pass the unbroken build and catch each defect in the right check.
 *
 * The point (x, y) in [-1, 1]^2 moves by 0.1 * action per step; obs = (x, y, t / max_steps);
 * reward = -|p|; no termination, truncated at max_steps; save / restore and an SVG frame
 * supported (built with OPTIONAL_NULL, not a defect: neither, and their functions NULL).
 * Built with WITH_PROGRESS_PREDICATES, the plugin also has a predicate generator over this space
 * (predicates.progress, below), with its own defects. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hilorl/abi.h"

#define MAX_STEPS 20u
#define MAGIC 0x50544231u /* "PTB1" */

typedef struct point_state {
  double x, y;
  uint32_t t;
  uint32_t running;
} point_state;

typedef struct point_env {
  point_state s;
  uint32_t resets;
  char error[160];
} point_env;

#ifdef BROKEN_SHARED_STATE
static point_state g_shared; /* the defect: every instance moves the same point */
#define STATE(e) (g_shared)
#else
#define STATE(e) ((e)->s)
#endif

static const double obs_low[3] = {-1, -1, 0}, obs_high[3] = {1, 1, 1};
static const double act_low[2] = {-1, -1}, act_high[2] = {1, 1};
static const char* const obs_names[3] = {"x", "y", "t"};
static const char* const act_names[2] = {"vx", "vy"};
static const char* const metric_names[1] = {"success"};

static uint64_t splitmix(uint64_t* s) {
  uint64_t z = (*s += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}
static double uniform(uint64_t* s, double lo, double hi) {
  return lo + (hi - lo) * (double)(splitmix(s) >> 11) * (1.0 / 9007199254740992.0);
}
static double clamp(double v, double lo, double hi) { return v < lo ? lo : v > hi ? hi : v; }

static void write_obs(const point_state* s, double* obs) {
  obs[0] = s->x;
  obs[1] = s->y;
#ifdef BROKEN_OBS_BOUNDS
  obs[2] = (double)s->t; /* the defect: the step count instead of its fraction, outside [0, 1] */
#else
  obs[2] = (double)s->t / MAX_STEPS;
#endif
}

#ifdef BROKEN_SHIPPED_ID
#define POINT_ID "env.highway" /* the defect: the id of a shipped environment */
#else
#define POINT_ID "env.point_broken"
#endif

/* The optional functions some builds leave out of the table. */
#define UNUSED_IN_SOME_BUILDS __attribute__((unused))

static hlr_status set_error(point_env* e, hlr_status st, const char* msg) {
  snprintf(e->error, sizeof e->error, "%s", msg);
  return st;
}

static void pt_destroy(void* self) { free(self); }
static const char* pt_last_error(void* self) { return ((point_env*)self)->error; }

static hlr_status pt_get_spec(void* self, hlr_env_spec* out) {
  (void)self;
  hlr_env_spec s;
  memset(&s, 0, sizeof s);
  s.struct_size = sizeof s;
  s.observation = (hlr_box){sizeof(hlr_box), 3, obs_low, obs_high, obs_names};
  s.action = (hlr_box){sizeof(hlr_box), 2, act_low, act_high, act_names};
  s.max_episode_steps = MAX_STEPS;
#ifdef OPTIONAL_NULL
  s.flags = 0; /* not a defect: no capabilities, and their functions left NULL */
#else
  s.flags = HLR_ENV_CAN_SAVE | HLR_ENV_CAN_RENDER;
#endif
#ifdef BROKEN_INITIATION
  s.flags |= HLR_ENV_HAS_INITIATION; /* the defect: declared, but the table has no skill_available */
#endif
  s.metric_count = 1;
  s.metric_names = metric_names;
  s.success_metric = 0;
  uint32_t n = out->struct_size && out->struct_size < sizeof s ? out->struct_size : (uint32_t)sizeof s;
  memcpy(out, &s, n);
  out->struct_size = n;
  return HLR_OK;
}

static hlr_status pt_reset(void* self, uint64_t seed, double* obs) {
  point_env* e = (point_env*)self;
  uint64_t r = seed;
  STATE(e).x = uniform(&r, -0.9, 0.9);
  STATE(e).y = uniform(&r, -0.9, 0.9);
#ifdef BROKEN_NONDET_RESET
  STATE(e).x = clamp(STATE(e).x + 1e-3 * (double)e->resets, -1, 1); /* the defect: depends on history */
#endif
  e->resets++;
  STATE(e).t = 0;
  STATE(e).running = 1;
  write_obs(&STATE(e), obs);
  e->error[0] = '\0';
  return HLR_OK;
}

static hlr_status pt_step(void* self, const double* action, double* obs, hlr_step_result* out) {
  point_env* e = (point_env*)self;
  point_state* s = &STATE(e);
  if (!s->running) return set_error(e, HLR_ERR_STATE, "step: no episode is running (call reset)");
#ifndef BROKEN_ACCEPTS_NAN
  for (int i = 0; i < 2; ++i)
    if (!isfinite(action[i])) return set_error(e, HLR_ERR_NUMERIC, "step: action is not finite");
#endif
#ifdef BROKEN_CRASH_STEP
  if (s->t == 2) {
    volatile int* volatile p = NULL;
    *p = 1; /* the defect: a NULL dereference on the third step */
  }
#endif
#ifdef BROKEN_HANG_STEP
  if (s->t == 2) {
    volatile unsigned long spin = 0;
    for (;;) ++spin; /* the defect: never returns */
  }
#endif
  double ax = action[0], ay = action[1];
#ifndef BROKEN_NO_CLIP
  ax = clamp(ax, act_low[0], act_high[0]);
  ay = clamp(ay, act_low[1], act_high[1]);
#endif
  s->x = clamp(s->x + 0.1 * ax, -1, 1);
  s->y = clamp(s->y + 0.1 * ay, -1, 1);
#ifdef BROKEN_ACCEPTS_NAN
  if (isnan(ax)) s->x = 0; /* NaN slips through clamp as the left value: the state changes */
#endif
  s->t++;
  write_obs(s, obs);
#ifdef BROKEN_NAN_OBS
  if (s->t == 5) obs[1] = NAN; /* the defect: a NaN in the observation */
#endif
  out->reward = -sqrt(s->x * s->x + s->y * s->y);
  out->terminated = 0;
#ifdef BROKEN_NO_TRUNCATE
  out->truncated = 0; /* the defect: the time limit is never signalled */
#else
  out->truncated = s->t >= MAX_STEPS ? 1u : 0u;
#endif
  if (out->truncated) s->running = 0;
  e->error[0] = '\0';
  return HLR_OK;
}

static hlr_status pt_metrics(void* self, double* out) {
  (void)self;
  out[0] = 0.0;
  return HLR_OK;
}
static hlr_status pt_skill_reset(void* self, uint32_t skill, uint64_t seed, double* obs) {
  (void)skill, (void)seed, (void)obs;
  return set_error((point_env*)self, HLR_ERR_UNSUPPORTED, "this environment has no skills");
}
static hlr_status pt_skill_status(void* self, uint32_t skill, double* reward, uint32_t* done) {
  (void)skill, (void)reward, (void)done;
  return set_error((point_env*)self, HLR_ERR_UNSUPPORTED, "this environment has no skills");
}

/* Blob: magic, x, y, t, running. */
#define BLOB_SIZE (4 + 8 + 8 + 4 + 4)
static hlr_status UNUSED_IN_SOME_BUILDS pt_save(void* self, uint8_t* buf, uint64_t cap, uint64_t* size) {
  point_env* e = (point_env*)self;
  uint32_t magic = MAGIC;
  if (size) *size = BLOB_SIZE;
  if (!buf || cap < BLOB_SIZE) return set_error(e, HLR_ERR_BUFFER_TOO_SMALL, "save_state: buffer too small");
  memcpy(buf, &magic, 4);
  memcpy(buf + 4, &STATE(e).x, 8);
  memcpy(buf + 12, &STATE(e).y, 8);
  memcpy(buf + 20, &STATE(e).t, 4);
  memcpy(buf + 24, &STATE(e).running, 4);
  return HLR_OK;
}
static hlr_status UNUSED_IN_SOME_BUILDS pt_restore(void* self, const uint8_t* buf, uint64_t size) {
  point_env* e = (point_env*)self;
  uint32_t magic = 0;
  if (!buf || size != BLOB_SIZE) return set_error(e, HLR_ERR_CORRUPT, "restore_state: wrong blob size");
  memcpy(&magic, buf, 4);
  if (magic != MAGIC) return set_error(e, HLR_ERR_CORRUPT, "restore_state: not a point state");
  point_state s;
  memcpy(&s.x, buf + 4, 8);
  memcpy(&s.y, buf + 12, 8);
  memcpy(&s.t, buf + 20, 4);
  memcpy(&s.running, buf + 24, 4);
  if (!isfinite(s.x) || !isfinite(s.y) || fabs(s.x) > 1 || fabs(s.y) > 1 || s.t > MAX_STEPS || s.running > 1)
    return set_error(e, HLR_ERR_CORRUPT, "restore_state: values out of range");
#ifdef BROKEN_BAD_RESTORE
  s.t = STATE(e).t; /* the defect: the step counter is not restored */
#endif
  STATE(e) = s;
  return HLR_OK;
}
static hlr_status UNUSED_IN_SOME_BUILDS pt_render(void* self, char* buf, uint64_t cap, uint64_t* size) {
  point_env* e = (point_env*)self;
#ifdef BROKEN_RENDER
  (void)buf, (void)cap, (void)size;
  return set_error(e, HLR_ERR_UNSUPPORTED, "render is not supported"); /* the defect: yet the flag is declared */
#else
  char svg[256];
  int n = snprintf(svg, sizeof svg,
                   "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"-1 -1 2 2\"><circle cx=\"%.4f\" cy=\"%.4f\" r=\"0.05\"/></svg>",
                   STATE(e).x, -STATE(e).y);
  if (n < 0 || (size_t)n >= sizeof svg) return set_error(e, HLR_ERR_INTERNAL, "render_svg: frame too long");
  if (size) *size = (uint64_t)n + 1;
  if (!buf || cap < (uint64_t)n + 1) return set_error(e, HLR_ERR_BUFFER_TOO_SMALL, "render_svg: buffer too small");
  memcpy(buf, svg, (size_t)n + 1);
  return HLR_OK;
#endif
}

/* The optional functions, present unless a build leaves them out. */
#if defined(OPTIONAL_NULL) || defined(BROKEN_SAVE_FLAG)
#define RESTORE_FN NULL /* BROKEN_SAVE_FLAG's defect: HLR_ENV_CAN_SAVE declared without restore_state */
#else
#define RESTORE_FN pt_restore
#endif
#if defined(OPTIONAL_NULL) || defined(BROKEN_RENDER_FLAG)
#define RENDER_FN NULL /* BROKEN_RENDER_FLAG's defect: HLR_ENV_CAN_RENDER declared without render_svg */
#else
#define RENDER_FN pt_render
#endif
#ifdef OPTIONAL_NULL
#define SAVE_FN NULL
#else
#define SAVE_FN pt_save
#endif

/* The ABI 1.1 way on purpose (capability flags, no get_extension): the host's 1.1 path. */
static const hlr_env_api pt_api = {sizeof(hlr_env_api), pt_destroy,     pt_last_error,   pt_get_spec,
                                   pt_reset,            pt_step,        pt_metrics,      pt_skill_reset,
                                   pt_skill_status,     SAVE_FN,        RESTORE_FN,      RENDER_FN,
                                   NULL,                NULL};

/* Accepts "{}" and the defaults only (the host resolves every config to the full defaults). */
static hlr_status parse_empty_config(const char* config, const char* who, char* error, uint32_t cap) {
  const char* p = config ? config : "";
  while (*p == ' ' || *p == '\n' || *p == '\t') ++p;
  if (*p != '{') {
    if (error && cap) snprintf(error, cap, "%s: config is not a JSON object", who);
    return HLR_ERR_INVALID_ARGUMENT;
  }
  for (++p; *p == ' ' || *p == '\n' || *p == '\t'; ++p) {
  }
  if (*p != '}') {
    if (error && cap) snprintf(error, cap, "%s: unknown config key in '%s' (no keys are accepted)", who, config);
    return HLR_ERR_INVALID_ARGUMENT;
  }
  return HLR_OK;
}

static hlr_status pt_create(const char* config, const hlr_host* host, void** self, char* error, uint32_t cap) {
  (void)host;
  *self = NULL;
  hlr_status st = parse_empty_config(config, POINT_ID, error, cap);
  if (st != HLR_OK) return st;
  *self = calloc(1, sizeof(point_env));
  return *self ? HLR_OK : HLR_ERR_INTERNAL;
}

#ifdef WITH_PROGRESS_PREDICATES
/* predicates.progress (built with WITH_PROGRESS_PREDICATES): "t >= e" for the edges 1/4, 1/2,
 * 3/4 of the feature named "t", so it binds only to the point's own space. Two defects:
 *   BROKEN_PRED_EDGE    t exactly on an edge counts for both sides: 1.5. Random points of the
 *                       box never hit an edge; the point's own episodes do (t = 5/20 at step 5).
 *   BROKEN_PRED_SOURCE  the source feature is off by one: t + 1, past the end of the space. */
#define EDGES 3u
static const double edges[EDGES] = {0.25, 0.5, 0.75};
static const char* const edge_ids[EDGES] = {"t>=0.25", "t>=0.5", "t>=0.75"};
static const char* const edge_texts[EDGES] = {"t is at least 1/4", "t is at least 1/2", "t is at least 3/4"};

typedef struct progress {
  uint32_t dim, t, bound;
  uint32_t source;
  char error[160];
} progress;

static void pr_destroy(void* self) { free(self); }
static const char* pr_last_error(void* self) { return ((progress*)self)->error; }
static hlr_status pr_bind(void* self, const hlr_box* b) {
  progress* p = (progress*)self;
  for (uint32_t i = 0; i < b->dim; ++i)
    if (b->names[i] && strcmp(b->names[i], "t") == 0) {
      p->dim = b->dim, p->t = i, p->bound = 1;
#ifdef BROKEN_PRED_SOURCE
      p->source = i + 1; /* the defect: off by one */
#else
      p->source = i;
#endif
      return HLR_OK;
    }
  snprintf(p->error, sizeof p->error, "predicates.progress: bind: the space has no feature named 't'");
  return HLR_ERR_INVALID_ARGUMENT;
}
static uint32_t pr_count(void* self) { return ((progress*)self)->bound ? EDGES : 0u; }
static hlr_status pr_describe(void* self, uint32_t i, hlr_predicate_info* out) {
  progress* p = (progress*)self;
  if (!p->bound || i >= EDGES) {
    snprintf(p->error, sizeof p->error, "predicates.progress: describe: index %u out of range", i);
    return HLR_ERR_INVALID_ARGUMENT;
  }
  out->id = edge_ids[i];
  out->text = edge_texts[i];
  out->source_count = 1;
  out->sources = &p->source;
  return HLR_OK;
}
static hlr_status pr_evaluate(void* self, uint32_t batch, const double* obs, double* out) {
  progress* p = (progress*)self;
  if (!p->bound) return HLR_ERR_STATE;
  for (uint32_t r = 0; r < batch; ++r)
    for (uint32_t k = 0; k < EDGES; ++k) {
      double t = obs[(size_t)r * p->dim + p->t];
      double v = t >= edges[k] ? 1.0 : 0.0;
#ifdef BROKEN_PRED_EDGE
      if (t == edges[k]) v += 0.5; /* the defect */
#endif
      out[(size_t)r * EDGES + k] = v;
    }
  return HLR_OK;
}
static const hlr_predicates_api pr_api = {sizeof(hlr_predicates_api), pr_destroy, pr_last_error, pr_bind,
                                          pr_count, pr_describe, pr_evaluate};
static hlr_status pr_create(const char* config, const hlr_host* host, void** self, char* error, uint32_t cap) {
  (void)host;
  *self = NULL;
  hlr_status st = parse_empty_config(config, "predicates.progress", error, cap);
  if (st != HLR_OK) return st;
  *self = calloc(1, sizeof(progress));
  return *self ? HLR_OK : HLR_ERR_INTERNAL;
}
#endif

static const hlr_component components[] = {{sizeof(hlr_component), HLR_KIND_ENV, POINT_ID,
                                            "A point in a box; built with one deliberate defect (or none).", "{}",
                                            pt_create, &pt_api}
#ifdef WITH_PROGRESS_PREDICATES
                                           ,
                                           {sizeof(hlr_component), HLR_KIND_PREDICATES, "predicates.progress",
                                            "Has the point's episode reached 1/4, 1/2, 3/4 of its steps?", "{}",
                                            pr_create, &pr_api}
#endif
};

HLR_EXPORT const hlr_plugin hlr_plugin_entry = {sizeof(hlr_plugin), HLR_ABI_VERSION_INIT, "point-broken", "1.0.0",
                                                NULL, NULL, sizeof components / sizeof components[0], components,
                                                NULL};
