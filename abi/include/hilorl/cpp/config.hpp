// hilorl ABI helper: a component's configuration. The config document is parsed strictly and
// merged over the component's defaults: invalid JSON and unknown keys are errors that name the
// key and suggest the closest known one. Header-only.
#ifndef HILORL_CPP_CONFIG_HPP
#define HILORL_CPP_CONFIG_HPP

#include <algorithm>
#include <initializer_list>
#include <string>
#include <string_view>
#include <unordered_set>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "hilorl/cpp/error.hpp"

namespace hilorl::sdk {

using json = nlohmann::json;

// Levenshtein distance, for "did you mean" suggestions.
inline size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diag = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

// The known key closest to `key`, or "" when nothing is reasonably close.
inline std::string closest_key(const std::string& key, const json& known) {
  std::string best;
  size_t best_d = std::max<size_t>(3, key.size() / 2) + 1;
  for (auto it = known.begin(); it != known.end(); ++it) {
    size_t d = edit_distance(key, it.key());
    if (d < best_d) best_d = d, best = it.key();
  }
  return best;
}

// A JSON value as it may be echoed in an error message (invalid UTF-8 replaced, not thrown on).
inline std::string excerpt_value(const json& v, size_t max = 64) {
  return excerpt(v.dump(-1, ' ', false, json::error_handler_t::replace), max);
}

// Deeper nesting than any config needs is an error: it also bounds the recursion of dumping or
// comparing a parsed value.
constexpr int kMaxConfigDepth = 64;

// A config document that is not JSON at all; parse_config's other errors (a duplicate key, too
// deep, a number out of range, a NUL byte) throw the plain Error.
struct SyntaxError : Error {
  using Error::Error;
};

// Parse a config document strictly, every error naming `where` and, inside the document, the key
// path: JSON text without NUL bytes (the JSON library stops reading at one and a C string ends
// there, so what follows would be dropped silently), no key twice in one object (the library
// would keep the last), at most kMaxConfigDepth levels of nesting, numbers within double's range.
inline json parse_config(std::string_view text, const std::string& where) {
  if (size_t nul = text.find('\0'); nul != std::string_view::npos)
    throw Error(HLR_ERR_INVALID_ARGUMENT,
                where + ": NUL byte at byte offset " + std::to_string(nul) + " (a config is JSON text)");
  struct Frame {
    bool array;
    size_t index = 0;  // arrays: the element being read
    std::string key;   // objects: the key being read
    std::unordered_set<std::string> keys;
  };
  std::vector<Frame> frames;
  auto path = [&] {
    std::string p;
    for (const Frame& f : frames) {
      if (f.array)
        p += "[" + std::to_string(f.index) + "]";
      else if (!f.keys.empty())
        p += (p.empty() ? "" : ".") + f.key;
    }
    return p.empty() ? std::string("the top level") : "'" + excerpt(p, 120) + "'";
  };
  using Event = json::parse_event_t;
  json::parser_callback_t track = [&](int depth, Event event, json& parsed) {
    switch (event) {
      case Event::object_start:
      case Event::array_start:
        if (depth >= kMaxConfigDepth)
          throw Error(HLR_ERR_INVALID_ARGUMENT, where + ": nested deeper than " + std::to_string(kMaxConfigDepth) +
                                                    " levels at " + path());
        frames.push_back(Frame{event == Event::array_start, 0, {}, {}});
        break;
      case Event::key: {
        Frame& f = frames.back();
        f.key = parsed.get_ref<const std::string&>();
        if (!f.keys.insert(f.key).second) throw Error(HLR_ERR_INVALID_ARGUMENT, where + ": duplicate key " + path());
        break;
      }
      case Event::object_end:
      case Event::array_end:
        frames.pop_back();
        [[fallthrough]];
      case Event::value:
        if (!frames.empty() && frames.back().array) ++frames.back().index;
        break;
    }
    return true;
  };
  try {
    return json::parse(text.begin(), text.end(), track);
  } catch (const json::parse_error& e) {
    // "[json.exception.parse_error.101] parse error at line 1, column 9: ...; last read: '<token>'"
    std::string why = e.what();
    if (size_t p = why.find("] "); p != std::string::npos) why.erase(0, p + 2);
    const std::string last = "; last read: '";
    if (size_t p = why.find(last); p != std::string::npos && why.back() == '\'') {
      const size_t from = p + last.size();
      why = why.substr(0, from) + excerpt(std::string_view(why).substr(from, why.size() - 1 - from), 40) + "'";
    }
    throw SyntaxError(HLR_ERR_INVALID_ARGUMENT, where + ": not valid JSON (" + (frames.empty() ? "" : "in " + path() + ", ") +
                                                    "byte " + std::to_string(e.byte) + "): " + excerpt(why, 320));
  } catch (const json::out_of_range& e) {
    // 406 "number overflow parsing '<token>'": the only range error the parser raises.
    std::string why = e.what();
    const size_t open = why.find('\''), close = why.rfind('\'');
    const std::string token = open < close ? why.substr(open + 1, close - open - 1) : why;
    throw Error(HLR_ERR_INVALID_ARGUMENT,
                where + ": the number at " + path() + " is out of range (beyond +-1.8e308): " + excerpt(token, 40));
  }
}

// Merge `user` over `defaults`, rejecting keys the defaults do not have. A non-empty object in
// the defaults is checked recursively; an empty object or any other value is replaced whole.
inline void merge_config(json& defaults, const json& user, const std::string& where) {
  if (!user.is_object())
    throw Error(HLR_ERR_INVALID_ARGUMENT, where + ": config must be a JSON object, got " +
                                              std::string(user.type_name()));
  for (auto it = user.begin(); it != user.end(); ++it) {
    const std::string path = where + "." + it.key();
    if (!defaults.contains(it.key())) {
      std::string msg = "unknown config key '" + excerpt(path, 120) + "'";
      std::string near = closest_key(it.key(), defaults);
      if (!near.empty()) msg += " (did you mean '" + near + "'?)";
      throw Error(HLR_ERR_INVALID_ARGUMENT, msg);
    }
    json& slot = defaults[it.key()];
    if (slot.is_object() && !slot.empty() && it.value().is_object())
      merge_config(slot, it.value(), path);
    else
      slot = it.value();
  }
}

// A component's resolved configuration: defaults with the user's values merged in.
class Config {
 public:
  // `user_json` "" means the defaults (as "{}" does).
  Config(std::string_view user_json, const char* defaults_json, std::string component_id)
      : id_(std::move(component_id)) {
    values_ = parse_config(defaults_json ? defaults_json : "{}", id_ + ": the plugin's default config");
    const json user = parse_config(user_json.empty() ? "{}" : user_json, id_ + ": config");
    merge_config(values_, user, id_);
  }
  Config(const char* user_json, const char* defaults_json, std::string component_id)
      : Config(std::string_view(user_json ? user_json : ""), defaults_json, std::move(component_id)) {}
  const json& json_value() const { return values_; }
  const std::string& id() const { return id_; }
  // A typed value; a wrong type is an error that names the key.
  template <class T>
  T get(const std::string& key) const {
    try {
      return values_.at(key).get<T>();
    } catch (const json::exception& e) {
      throw Error(HLR_ERR_INVALID_ARGUMENT, id_ + "." + key + ": " + e.what());
    }
  }
  const json& at(const std::string& key) const { return values_.at(key); }
  // A string key that names one of `options`, mapped to its value; anything else is an error
  // that names the key and lists the options: c.choice("noise", {{"gaussian", N::g}, {"ou", N::ou}}).
  template <class T>
  T choice(const std::string& key, std::initializer_list<std::pair<const char*, T>> options) const {
    const json& j = values_.at(key);
    std::string list;
    for (const auto& o : options) list += std::string(list.empty() ? "" : ", ") + "\"" + o.first + "\"";
    if (j.is_string())
      for (const auto& o : options)
        if (j.get<std::string>() == o.first) return o.second;
    throw Error(HLR_ERR_INVALID_ARGUMENT, id_ + "." + key + ": " + excerpt_value(j) + " is not one of " + list);
  }

 private:
  std::string id_;
  json values_;
};

}  // namespace hilorl::sdk

#endif
