// hilorl ABI: the header-only C++ helper that turns a plain C++ class into a component's C tables.
//
//   class MyEnv : public hilorl::sdk::Env { ... };           // a plain class
//   static const hlr_component kComponents[] = {
//       hilorl::sdk::env_component<MyEnv>("env.mine", "What it is.", kMyDefaults)};
//   HLR_SDK_PLUGIN("my-plugin", "0.1.0", kComponents)
//
// One header per concern, all included here for plugin authors:
//   error.hpp       sdk::Error, require, excerpt
//   config.hpp      sdk::Config: strict parsing, merging over the defaults, closest_key
//   interfaces.hpp  the component classes (Env, Predicates, Policy, Planner), Box, Host
//   adapters.hpp    the boundary: class -> C table, exceptions -> statuses, HLR_SDK_PLUGIN
//   serial.hpp      save blobs: Writer, Reader, fnv1a
#ifndef HILORL_CPP_PLUGIN_HPP
#define HILORL_CPP_PLUGIN_HPP

#include "hilorl/cpp/adapters.hpp"
#include "hilorl/cpp/config.hpp"
#include "hilorl/cpp/error.hpp"
#include "hilorl/cpp/interfaces.hpp"
#include "hilorl/cpp/serial.hpp"

#endif
