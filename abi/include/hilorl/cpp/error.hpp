// hilorl ABI helper: the exception a C++ component throws to choose its status code, and the
// excerpt of an input that an error message may echo. Header-only.
#ifndef HILORL_CPP_ERROR_HPP
#define HILORL_CPP_ERROR_HPP

#include <cstdio>
#include <stdexcept>
#include <string>
#include <string_view>

#include "hilorl/types.h"

namespace hilorl::sdk {

// Throw this to choose the status code; any other exception becomes HLR_ERR_INTERNAL.
struct Error : std::runtime_error {
  hlr_status status;
  Error(hlr_status s, const std::string& what) : std::runtime_error(what), status(s) {}
};

inline void require(bool ok, hlr_status status, const std::string& what) {
  if (!ok) throw Error(status, what);
}
// For literals: builds no std::string unless the check fails (the step / act paths must not
// allocate).
inline void require(bool ok, hlr_status status, const char* what) {
  if (!ok) throw Error(status, what);
}

// `text` as it may be echoed in an error message: at most `max` bytes (cut at a UTF-8 character
// boundary, "..." appended) with control characters written as \xNN, so that an error never
// repeats a large input or prints raw control bytes.
inline std::string excerpt(std::string_view text, size_t max = 64) {
  std::string out;
  size_t i = 0;
  for (; i < text.size() && out.size() < max; ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c < 0x20 || c == 0x7f) {
      char hex[5];
      std::snprintf(hex, sizeof hex, "\\x%02x", c);
      out += hex;
    } else {
      out += static_cast<char>(c);
    }
  }
  if (i < text.size()) {
    // Drop a multi-byte character the cut may have split.
    while (!out.empty() && (static_cast<unsigned char>(out.back()) & 0xC0) == 0x80) out.pop_back();
    if (!out.empty() && static_cast<unsigned char>(out.back()) >= 0xC0) out.pop_back();
    out += "...";
  }
  return out;
}

}  // namespace hilorl::sdk

#endif
