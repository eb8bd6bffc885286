// Compiled as C++20 with -Wall -Wextra -Werror: the ABI and the C++ helper.
#include "hilorl/abi.h"
#include "hilorl/cpp/plugin.hpp"

extern "C" uint32_t hlr_test_c_sizes(void);
uint32_t hlr_test_cpp_sizes() {
  return static_cast<uint32_t>(sizeof(hlr_plugin) + sizeof(hlr_component) + sizeof(hlr_env_api) + sizeof(hlr_env_spec) +
                               sizeof(hlr_predicates_api) + sizeof(hlr_policy_api) + sizeof(hlr_planner_api));
}
