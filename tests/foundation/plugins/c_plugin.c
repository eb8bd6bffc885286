/* A plugin written in plain C11 (compiled with -Wall -Wextra -Werror -pedantic): proves the ABI
 * headers are C, and that the loader works with a plugin that does not use the C++ helper.
 * predicates.c_sign: one predicate per observation feature, true when the feature is > 0. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hilorl/abi.h"

typedef struct sign_self {
  uint32_t dim;
  char error[128];
  char text[64];
} sign_self;

static void sign_destroy(void* self) { free(self); }
static const char* sign_last_error(void* self) { return ((sign_self*)self)->error; }
static hlr_status sign_bind(void* self, const hlr_box* obs) {
  sign_self* s = (sign_self*)self;
  if (!obs || obs->dim == 0) {
    snprintf(s->error, sizeof s->error, "bind: empty observation space");
    return HLR_ERR_INVALID_ARGUMENT;
  }
  s->dim = obs->dim;
  return HLR_OK;
}
static uint32_t sign_count(void* self) { return ((sign_self*)self)->dim; }
static hlr_status sign_describe(void* self, uint32_t i, hlr_predicate_info* out) {
  sign_self* s = (sign_self*)self;
  static uint32_t sources[1];
  if (i >= s->dim) {
    snprintf(s->error, sizeof s->error, "describe: index %u out of range", (unsigned)i);
    return HLR_ERR_INVALID_ARGUMENT;
  }
  snprintf(s->text, sizeof s->text, "x%u > 0", (unsigned)i);
  sources[0] = i;
  out->id = s->text;
  out->text = s->text;
  out->source_count = 1;
  out->sources = sources;
  return HLR_OK;
}
static hlr_status sign_evaluate(void* self, uint32_t batch, const double* obs, double* out) {
  sign_self* s = (sign_self*)self;
  for (uint32_t k = 0; k < batch * s->dim; ++k) out[k] = obs[k] > 0.0 ? 1.0 : 0.0;
  return HLR_OK;
}

static const hlr_predicates_api sign_api = {sizeof(hlr_predicates_api), sign_destroy, sign_last_error, sign_bind,
                                            sign_count, sign_describe, sign_evaluate};

static hlr_status sign_create(const char* config, const hlr_host* host, void** self, char* error, uint32_t cap) {
  (void)host;
  if (!config || strstr(config, "\"fail\":true")) {
    snprintf(error, cap, "predicates.c_sign: refusing to start because 'fail' is true");
    return HLR_ERR_INVALID_ARGUMENT;
  }
  *self = calloc(1, sizeof(sign_self));
  return *self ? HLR_OK : HLR_ERR_INTERNAL;
}

static const hlr_component components[] = {{sizeof(hlr_component), HLR_KIND_PREDICATES, "predicates.c_sign",
                                            "One predicate per feature: x_i > 0.", "{\"fail\": false}",
                                            sign_create, &sign_api}};

HLR_EXPORT const hlr_plugin hlr_plugin_entry = {sizeof(hlr_plugin), HLR_ABI_VERSION_INIT, "c-sign", "1.0.0", NULL,
                                                NULL, 1, components, NULL};
