// The host's config service (hilorl.host.config/1, hilorl/ext/host_config.h): typed reads by key
// path from a parsed config, so a plain-C plugin needs no JSON parser. Every error names the key
// path and what was found there.
#include "hilorl/core/registry.hpp"

#include <cmath>
#include <cstring>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "hilorl/cpp/config.hpp"

using nlohmann::json;

struct hlr_config {
  json doc;
  std::string error;
};

namespace hilorl {
namespace {

struct PathError {
  std::string message;
};

std::string describe(const json& v) {
  switch (v.type()) {
    case json::value_t::object: return "an object";
    case json::value_t::array: return "an array of " + std::to_string(v.size()) + " elements";
    case json::value_t::string: return "a string " + sdk::excerpt_value(v);
    case json::value_t::boolean: return v.get<bool>() ? "true" : "false";
    case json::value_t::null: return "null";
    default: return "a number " + sdk::excerpt_value(v);
  }
}

std::string quote(std::string_view path) { return "'" + sdk::excerpt(path, 120) + "'"; }
// The value a path prefix led to, for messages: "the top level" or 'a.b'.
std::string at(std::string_view prefix) { return prefix.empty() ? "the top level" : quote(prefix); }

[[noreturn]] void malformed(std::string_view path, size_t byte, const char* why) {
  throw PathError{"malformed key path " + quote(path) + " at byte " + std::to_string(byte) + ": " + why};
}

// The value at `path`: keys separated by '.', array elements by [index].
const json& resolve(const json& doc, std::string_view path) {
  if (path.empty()) malformed(path, 0, "empty path");
  const json* v = &doc;
  size_t i = 0;
  while (i < path.size()) {
    if (path[i] == '[') {
      if (i == 0) malformed(path, 0, "a path starts with a key");
      const size_t close = path.find(']', i);
      if (close == std::string_view::npos) malformed(path, i, "'[' without ']'");
      const std::string_view digits = path.substr(i + 1, close - i - 1);
      if (digits.empty() || digits.size() > 18 || digits.find_first_not_of("0123456789") != std::string_view::npos)
        malformed(path, i + 1, "an index is a non-negative integer");
      const uint64_t index = std::stoull(std::string(digits));
      const std::string_view prefix = path.substr(0, i);
      if (!v->is_array()) throw PathError{quote(path.substr(0, close + 1)) + ": " + at(prefix) + " is " + describe(*v) + ", not an array"};
      if (index >= v->size())
        throw PathError{quote(path.substr(0, close + 1)) + ": index " + std::to_string(index) + " out of range (" + at(prefix) +
                        " has " + std::to_string(v->size()) + " elements)"};
      v = &(*v)[index];
      i = close + 1;
      if (i < path.size() && path[i] != '.' && path[i] != '[') malformed(path, i, "expected '.' or '[' after ']'");
    } else {
      const size_t end = std::min(path.find_first_of(".[]", i), path.size());
      if (end == i) malformed(path, i, path[i] == ']' ? "']' without '['" : "empty key");
      const std::string key(path.substr(i, end - i));
      const std::string_view prefix = path.substr(0, i ? i - 1 : 0);
      if (!v->is_object()) throw PathError{quote(path.substr(0, end)) + ": " + at(prefix) + " is " + describe(*v) + ", not an object"};
      const auto it = v->find(key);
      if (it == v->end()) {
        std::string msg = quote(path.substr(0, end)) + ": no key '" + sdk::excerpt(key, 60) + "' in " + at(prefix);
        const std::string near = sdk::closest_key(key, *v);
        throw PathError{msg + (near.empty() ? "" : " (did you mean '" + near + "'?)")};
      }
      v = &*it;
      i = end;
    }
    if (i == path.size()) break;
    if (path[i] == '.') {
      if (++i == path.size()) malformed(path, i, "empty key at the end");
    } else if (path[i] == ']') {
      malformed(path, i, "']' without '['");
    }
  }
  return *v;
}

// Run one read on a handle: the value at `path` through `get`, which throws PathError on a type
// mismatch; the handle's error is cleared on success.
template <class F>
hlr_status read(hlr_config* c, const char* path, const void* out, F&& get) noexcept {
  if (!c) return HLR_ERR_INVALID_ARGUMENT;
  try {
    if (!path) throw PathError{"the key path is NULL"};
    if (!out) throw PathError{quote(path) + ": out is NULL"};
    const json& v = resolve(c->doc, path);
    get(v, [&](const char* expected) {
      throw PathError{quote(path) + ": expected " + expected + ", found " + describe(v)};
    });
    c->error.clear();
    return HLR_OK;
  } catch (const PathError& e) {
    c->error = e.message;
  } catch (const std::exception& e) {
    c->error = quote(path ? path : "") + ": " + e.what();
  }
  return HLR_ERR_INVALID_ARGUMENT;
}

hlr_status parse(void*, const char* text, const char* defaults, const char* component, hlr_config** out, char* error,
                 uint32_t cap) noexcept {
  auto say = [&](const std::string& msg) {
    if (!error || cap == 0) return;
    const size_t n = std::min<size_t>(msg.size(), cap - 1);
    std::memcpy(error, msg.data(), n);
    error[n] = '\0';
  };
  if (!out) return say("parse: out is NULL"), HLR_ERR_INVALID_ARGUMENT;
  *out = nullptr;
  if (!text) return say("parse: the config text is NULL"), HLR_ERR_INVALID_ARGUMENT;
  try {
    const std::string id = component && *component ? component : "config";
    // The same parsing and merging as the host's and the C++ helper's, so the three agree.
    *out = new hlr_config{defaults ? sdk::Config(text, defaults, id).json_value() : sdk::parse_config(text, id), {}};
    return HLR_OK;
  } catch (const std::exception& e) {
    say(e.what());
    return HLR_ERR_INVALID_ARGUMENT;
  }
}

void release(hlr_config* c) { delete c; }
const char* last_error(const hlr_config* c) { return c ? c->error.c_str() : "the config handle is NULL"; }

hlr_status number(hlr_config* c, const char* path, double* out) {
  return read(c, path, out, [&](const json& v, auto fail) {
    if (!v.is_number()) fail("a number");
    *out = v.get<double>();
  });
}

hlr_status integer(hlr_config* c, const char* path, int64_t* out) {
  return read(c, path, out, [&](const json& v, auto fail) {
    if (v.is_number_unsigned() && v.get<uint64_t>() <= static_cast<uint64_t>(INT64_MAX)) {
      *out = static_cast<int64_t>(v.get<uint64_t>());
    } else if (v.is_number_integer() && !v.is_number_unsigned()) {
      *out = v.get<int64_t>();
    } else if (v.is_number_float() && std::trunc(v.get<double>()) == v.get<double>() && std::fabs(v.get<double>()) < 9.2e18) {
      *out = static_cast<int64_t>(v.get<double>());  // "1e6" is an integer written as a float
    } else {
      fail("an integer within int64");
    }
  });
}

hlr_status boolean(hlr_config* c, const char* path, uint32_t* out) {
  return read(c, path, out, [&](const json& v, auto fail) {
    if (!v.is_boolean()) fail("true or false");
    *out = v.get<bool>() ? 1u : 0u;
  });
}

hlr_status string(hlr_config* c, const char* path, const char** out) {
  return read(c, path, out, [&](const json& v, auto fail) {
    if (!v.is_string()) fail("a string");
    *out = v.get_ref<const std::string&>().c_str();
  });
}

hlr_status length(hlr_config* c, const char* path, uint64_t* out) {
  return read(c, path, out, [&](const json& v, auto fail) {
    if (!v.is_array()) fail("an array");
    *out = v.size();
  });
}

const hlr_host_config g_config = {sizeof(hlr_host_config), &parse, &release, &last_error, &number, &integer,
                                  &boolean, &string, &length};

}  // namespace

const hlr_host_config* host_config_service() { return &g_config; }

}  // namespace hilorl
