// A plugin built for a future ABI major: the loader must refuse it, naming both versions.
#include "hilorl/plugin.h"
extern "C" HLR_EXPORT const hlr_plugin hlr_plugin_entry;
extern "C" HLR_EXPORT const hlr_plugin hlr_plugin_entry = {
    sizeof(hlr_plugin), {HLR_ABI_VERSION_MAJOR + 1, 0, 0}, "bad-abi", "9.9.9", nullptr, nullptr, 0, nullptr, nullptr};
