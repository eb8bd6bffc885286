// The core's one exception type: every failure names what failed and where, and carries the ABI
// status it maps to (the embedding API returns it).
#pragma once
#include <stdexcept>
#include <string>

#include "hilorl/types.h"

namespace hilorl {

struct Error : std::runtime_error {
  // Most of the core's errors are about what it was given (a config, a file, an argument).
  explicit Error(const std::string& what, hlr_status s = HLR_ERR_INVALID_ARGUMENT) : std::runtime_error(what), status(s) {}
  hlr_status status;
};

// A count that must be at least `least` (episodes, traces, workers): an error naming it otherwise.
inline void require_at_least(unsigned long long value, unsigned long long least, const std::string& what) {
  if (value < least) throw Error(what + " must be at least " + std::to_string(least) + ", got " + std::to_string(value));
}

}  // namespace hilorl
