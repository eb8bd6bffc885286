/* Compiled as C11 with -Wall -Wextra -Werror -pedantic: every ABI header is plain C. */
#include "hilorl/abi.h"
#include "hilorl/env.h"
#include "hilorl/ext/env.h"
#include "hilorl/ext/host_config.h"
#include "hilorl/planner.h"
#include "hilorl/policy.h"
#include "hilorl/predicates.h"
#include "hilorl/types.h"

uint32_t hlr_test_c_sizes(void);
uint32_t hlr_test_c_sizes(void) {
  return (uint32_t)(sizeof(hlr_plugin) + sizeof(hlr_component) + sizeof(hlr_env_api) + sizeof(hlr_env_spec) +
                    sizeof(hlr_predicates_api) + sizeof(hlr_policy_api) + sizeof(hlr_planner_api) + sizeof(hlr_env_skills) +
                    sizeof(hlr_env_initiation) + sizeof(hlr_env_state) + sizeof(hlr_env_render_svg) +
                    sizeof(hlr_env_predicate_hints) + sizeof(hlr_predicate_hint) + sizeof(hlr_host_config));
}
