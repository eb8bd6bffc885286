/* A correct predicate generator (x_i > 0) built without hidden visibility or the version script,
 * so its helpers leak into the dynamic symbol table. The kit reports library.exports. */
#include <stdio.h>
#include <stdlib.h>

#include "hilorl/abi.h"

typedef struct sign_self {
  uint32_t dim;
  uint32_t sources[64];
  char ids[64][16];
  char error[96];
} sign_self;

/* Leaked: not static, default visibility. */
int leaky_helper_count(const sign_self* s) { return (int)s->dim; }
double leaky_threshold = 0.0;

static void sg_destroy(void* self) { free(self); }
static const char* sg_error(void* self) { return ((sign_self*)self)->error; }
static hlr_status sg_bind(void* self, const hlr_box* obs) {
  sign_self* s = (sign_self*)self;
  if (!obs || obs->dim == 0 || obs->dim > 64) {
    snprintf(s->error, sizeof s->error, "bind: the observation needs 1..64 features");
    return HLR_ERR_INVALID_ARGUMENT;
  }
  s->dim = obs->dim;
  for (uint32_t i = 0; i < s->dim; ++i) {
    s->sources[i] = i;
    snprintf(s->ids[i], sizeof s->ids[i], "x%u>0", (unsigned)i);
  }
  return HLR_OK;
}
static uint32_t sg_count(void* self) { return (uint32_t)leaky_helper_count((sign_self*)self); }
static hlr_status sg_describe(void* self, uint32_t i, hlr_predicate_info* out) {
  sign_self* s = (sign_self*)self;
  if (i >= s->dim) {
    snprintf(s->error, sizeof s->error, "describe: index %u out of range", (unsigned)i);
    return HLR_ERR_INVALID_ARGUMENT;
  }
  out->id = s->ids[i];
  out->text = s->ids[i];
  out->source_count = 1;
  out->sources = &s->sources[i];
  return HLR_OK;
}
static hlr_status sg_evaluate(void* self, uint32_t batch, const double* obs, double* out) {
  sign_self* s = (sign_self*)self;
  for (uint32_t k = 0; k < batch * s->dim; ++k) out[k] = obs[k] > leaky_threshold ? 1.0 : 0.0;
  return HLR_OK;
}
static const hlr_predicates_api sg_api = {sizeof(hlr_predicates_api), sg_destroy, sg_error, sg_bind,
                                          sg_count, sg_describe, sg_evaluate};
static hlr_status sg_create(const char* config, const hlr_host* host, void** self, char* error, uint32_t cap) {
  (void)host;
  *self = NULL;
  if (!config || config[0] != '{' || config[1] != '}') {
    if (error && cap) snprintf(error, cap, "predicates.leaky_sign: no config keys are accepted");
    return HLR_ERR_INVALID_ARGUMENT;
  }
  *self = calloc(1, sizeof(sign_self));
  return *self ? HLR_OK : HLR_ERR_INTERNAL;
}
static const hlr_component components[] = {{sizeof(hlr_component), HLR_KIND_PREDICATES, "predicates.leaky_sign",
                                            "One predicate per feature: x_i > 0.", "{}", sg_create, &sg_api}};
HLR_EXPORT const hlr_plugin hlr_plugin_entry = {sizeof(hlr_plugin), HLR_ABI_VERSION_INIT, "leaky-sign", "1.0.0",
                                                NULL, NULL, 1, components, NULL};
