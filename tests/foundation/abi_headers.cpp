// Compiled as C++20 with -Wall -Wextra -Werror: the ABI and the C++ helper.
#include "hilorl/abi.h"
#include "hilorl/cpp/plugin.hpp"
#include "hilorl/ext/env.h"
#include "hilorl/ext/host_config.h"

#include <cstddef>

// Appended, never moved: the ABI 1.1 layout stays where a 1.1 plugin put it.
static_assert(offsetof(hlr_env_api, get_extension) == offsetof(hlr_env_api, skill_available) + sizeof(void*));
static_assert(offsetof(hlr_host, get_extension) == offsetof(hlr_host, log) + sizeof(void*));

extern "C" uint32_t hlr_test_c_sizes(void);
uint32_t hlr_test_cpp_sizes() {
  return static_cast<uint32_t>(sizeof(hlr_plugin) + sizeof(hlr_component) + sizeof(hlr_env_api) + sizeof(hlr_env_spec) +
                               sizeof(hlr_predicates_api) + sizeof(hlr_policy_api) + sizeof(hlr_planner_api) + sizeof(hlr_env_skills) +
                               sizeof(hlr_env_initiation) + sizeof(hlr_env_state) + sizeof(hlr_env_render_svg) +
                               sizeof(hlr_env_predicate_hints) + sizeof(hlr_predicate_hint) + sizeof(hlr_host_config));
}
