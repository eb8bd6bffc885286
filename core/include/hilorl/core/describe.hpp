// Everything a plugin author or user needs about one component, from the component itself (so it
// is never stale): `hilorl describe ID`, the embedding API and the bindings print this.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "hilorl/core/registry.hpp"

namespace hilorl {

struct DescribeOptions {
  std::string config = "";  // the component's config (JSON text, "" = its defaults)
  // For a predicate generator: the environment whose observation it is bound to, and its config
  // ("" = none: the generator's predicates are not listed). Its "env-default" config is the
  // environment's default predicate configuration, as in training.
  std::string env, env_config;
};

// {kind, id, description, file, plugin, plugin_version, abi_version, config: [{key, default, type,
// meaning}], ...}; an environment adds observation / action (index, name, low, high), episode
// steps, metrics (the success metric marked), skills, capabilities and its default predicates; a
// predicate generator bound to an environment adds its predicates (id, text, source features).
nlohmann::json describe_component(const Registry& reg, const std::string& id, const DescribeOptions& o = {});

// The text `hilorl describe` prints for a description.
std::string describe_text(const nlohmann::json& d);

}  // namespace hilorl
