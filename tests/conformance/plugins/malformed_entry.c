/* An entry the loader must refuse and the kit must report without crashing itself, built once
 * per defect:
 *   NULL_COMPONENTS  component_count 3 and a NULL components list
 *   NULL_API         one component whose api table is NULL
 * library.load and library.load_unload fail with a message naming the defect. */
#include <stdlib.h>

#include "hilorl/abi.h"

#ifdef NULL_API
static hlr_status nop_create(const char* config, const hlr_host* host, void** self, char* error, uint32_t cap) {
  (void)config, (void)host, (void)error, (void)cap;
  *self = calloc(1, 8);
  return *self ? HLR_OK : HLR_ERR_INTERNAL;
}
static const hlr_component components[] = {
    {sizeof(hlr_component), HLR_KIND_PREDICATES, "predicates.no_api", "A component without a function table.", "{}",
     nop_create, NULL}};
HLR_EXPORT const hlr_plugin hlr_plugin_entry = {sizeof(hlr_plugin), HLR_ABI_VERSION_INIT, "null-api", "1.0.0", NULL, NULL,
                                                1, components, NULL};
#else
HLR_EXPORT const hlr_plugin hlr_plugin_entry = {sizeof(hlr_plugin), HLR_ABI_VERSION_INIT, "null-components", "1.0.0",
                                                NULL, NULL, 3, NULL, NULL};
#endif
