/* A plugin built for the next ABI major: its components look fine, but the host must refuse
 * to touch them. The kit reports library.abi as a failure naming both versions. */
#include <stdlib.h>

#include "hilorl/abi.h"

static void nop_destroy(void* self) { free(self); }
static const char* nop_error(void* self) {
  (void)self;
  return "";
}
static hlr_status nop_create(const char* config, const hlr_host* host, void** self, char* error, uint32_t cap) {
  (void)config, (void)host, (void)error, (void)cap;
  *self = calloc(1, 8);
  return HLR_OK;
}
static const hlr_predicates_api nop_api = {sizeof(hlr_predicates_api), nop_destroy, nop_error, NULL, NULL, NULL, NULL};
static const hlr_component components[] = {
    {sizeof(hlr_component), HLR_KIND_PREDICATES, "predicates.future", "From the future.", "{}", nop_create, &nop_api}};

HLR_EXPORT const hlr_plugin hlr_plugin_entry = {
    sizeof(hlr_plugin), {HLR_ABI_VERSION_MAJOR + 1u, 0, 0}, "future-abi", "2.0.0", NULL, NULL, 1, components, NULL};
