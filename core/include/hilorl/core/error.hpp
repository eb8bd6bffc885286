// The core's one exception type: every failure names what failed and where.
#pragma once
#include <stdexcept>
#include <string>

namespace hilorl {

struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace hilorl
