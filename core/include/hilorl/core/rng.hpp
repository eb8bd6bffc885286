// The core uses the SDK's seeded generator (one implementation for the core and the plugins).
#pragma once
#include "hilorl/cpp/rng.hpp"

namespace hilorl {
using Rng = sdk::Rng;
}  // namespace hilorl
