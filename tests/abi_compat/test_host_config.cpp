// The host's config service (hilorl.host.config/1): typed reads by key path, and errors that name
// the key path and what was found.
#include <gtest/gtest.h>

#include <string>

#include "hilorl/core/registry.hpp"

namespace {

const hlr_host_config& svc() {
  const hlr_host* host = hilorl::default_host();
  return *static_cast<const hlr_host_config*>(host->get_extension(host->ctx, HLR_EXT_HOST_CONFIG));
}

struct Doc {
  hlr_config* c = nullptr;
  explicit Doc(const char* json) {
    char err[256] = "";
    EXPECT_EQ(svc().parse(nullptr, json, nullptr, nullptr, &c, err, sizeof err), HLR_OK) << err;
  }
  ~Doc() { svc().release(c); }
  std::string error() const { return svc().last_error(c); }
};

const char* kDoc = R"({"lanes": 3, "speed": 2.5, "big": 1e6, "on": true, "name": "ego",
  "a": {"b": [{"c": 1}, {"c": 2}, {"c": 7, "d": [0.5, "x"]}]}, "empty": [], "huge": 1e300, "neg": -4})";

}  // namespace

TEST(HostConfig, ReadsKnownValues) {
  Doc d(kDoc);
  double x = 0;
  int64_t i = 0;
  uint32_t b = 0;
  const char* s = nullptr;
  uint64_t n = 0;
  EXPECT_EQ(svc().number(d.c, "speed", &x), HLR_OK);
  EXPECT_EQ(x, 2.5);
  EXPECT_EQ(svc().number(d.c, "lanes", &x), HLR_OK);  // an integer is a number too
  EXPECT_EQ(x, 3.0);
  EXPECT_EQ(svc().integer(d.c, "lanes", &i), HLR_OK);
  EXPECT_EQ(i, 3);
  EXPECT_EQ(svc().integer(d.c, "big", &i), HLR_OK);  // 1e6 is integral
  EXPECT_EQ(i, 1000000);
  EXPECT_EQ(svc().integer(d.c, "neg", &i), HLR_OK);
  EXPECT_EQ(i, -4);
  EXPECT_EQ(svc().boolean(d.c, "on", &b), HLR_OK);
  EXPECT_EQ(b, 1u);
  EXPECT_EQ(svc().string(d.c, "name", &s), HLR_OK);
  EXPECT_STREQ(s, "ego");
  EXPECT_EQ(svc().length(d.c, "empty", &n), HLR_OK);
  EXPECT_EQ(n, 0u);
  EXPECT_EQ(d.error(), "");
}

TEST(HostConfig, ReadsNestedPaths) {
  Doc d(kDoc);
  int64_t i = 0;
  double x = 0;
  uint64_t n = 0;
  const char* s = nullptr;
  EXPECT_EQ(svc().length(d.c, "a.b", &n), HLR_OK);
  EXPECT_EQ(n, 3u);
  EXPECT_EQ(svc().integer(d.c, "a.b[2].c", &i), HLR_OK);
  EXPECT_EQ(i, 7);
  EXPECT_EQ(svc().number(d.c, "a.b[2].d[0]", &x), HLR_OK);
  EXPECT_EQ(x, 0.5);
  EXPECT_EQ(svc().string(d.c, "a.b[2].d[1]", &s), HLR_OK);
  EXPECT_STREQ(s, "x");
}

namespace {

// The status and message of a failed read; *out must stay unchanged.
template <class T, class F>
std::string error_of(F&& get, const char* path, const char* json = kDoc) {
  Doc d(json);
  T out{};
  const T before = out;
  EXPECT_EQ(get(d.c, path, &out), HLR_ERR_INVALID_ARGUMENT) << path;
  EXPECT_EQ(out, before) << path;
  return d.error();
}

std::string number_error(const char* path) { return error_of<double>(svc().number, path); }

}  // namespace

TEST(HostConfig, EveryErrorNamesTheKeyPath) {
  EXPECT_EQ(number_error("name"), "'name': expected a number, found a string \"ego\"");
  EXPECT_EQ(number_error("speeed"), "'speeed': no key 'speeed' in the top level (did you mean 'speed'?)");
  EXPECT_EQ(number_error("a.b[2].e"), "'a.b[2].e': no key 'e' in 'a.b[2]' (did you mean 'c'?)");
  EXPECT_EQ(number_error("a.b[2].zzzz"), "'a.b[2].zzzz': no key 'zzzz' in 'a.b[2]'");
  EXPECT_EQ(number_error("a.b[3].c"), "'a.b[3]': index 3 out of range ('a.b' has 3 elements)");
  EXPECT_EQ(number_error("a.b.c"), "'a.b.c': 'a.b' is an array of 3 elements, not an object");
  EXPECT_EQ(number_error("lanes[0]"), "'lanes[0]': 'lanes' is a number 3, not an array");
  EXPECT_EQ(number_error("a"), "'a': expected a number, found an object");
  EXPECT_EQ(error_of<int64_t>(svc().integer, "speed"), "'speed': expected an integer within int64, found a number 2.5");
  EXPECT_EQ(error_of<int64_t>(svc().integer, "huge"), "'huge': expected an integer within int64, found a number 1e+300");
  EXPECT_EQ(error_of<uint32_t>(svc().boolean, "lanes"), "'lanes': expected true or false, found a number 3");
  EXPECT_EQ(error_of<const char*>(svc().string, "on"), "'on': expected a string, found true");
  EXPECT_EQ(error_of<uint64_t>(svc().length, "a"), "'a': expected an array, found an object");
}

TEST(HostConfig, MalformedPathsAreErrors) {
  EXPECT_EQ(number_error(""), "malformed key path '' at byte 0: empty path");
  EXPECT_EQ(number_error("a..b"), "malformed key path 'a..b' at byte 2: empty key");
  EXPECT_EQ(number_error(".a"), "malformed key path '.a' at byte 0: empty key");
  EXPECT_EQ(number_error("a."), "malformed key path 'a.' at byte 2: empty key at the end");
  EXPECT_EQ(number_error("a.b[x]"), "malformed key path 'a.b[x]' at byte 4: an index is a non-negative integer");
  EXPECT_EQ(number_error("a.b[-1]"), "malformed key path 'a.b[-1]' at byte 4: an index is a non-negative integer");
  EXPECT_EQ(number_error("a.b[]"), "malformed key path 'a.b[]' at byte 4: an index is a non-negative integer");
  EXPECT_EQ(number_error("a.b[1"), "malformed key path 'a.b[1' at byte 3: '[' without ']'");
  EXPECT_EQ(number_error("a]"), "malformed key path 'a]' at byte 1: ']' without '['");
  EXPECT_EQ(number_error("[0]"), "malformed key path '[0]' at byte 0: a path starts with a key");
  EXPECT_EQ(number_error("a.b[0]c"), "malformed key path 'a.b[0]c' at byte 6: expected '.' or '[' after ']'");
}

TEST(HostConfig, ParseErrorsAndNullArguments) {
  hlr_config* c = reinterpret_cast<hlr_config*>(1);
  char err[256] = "";
  EXPECT_EQ(svc().parse(nullptr, "{\"a\": 1, \"a\": 2}", nullptr, "env.x", &c, err, sizeof err), HLR_ERR_INVALID_ARGUMENT);
  EXPECT_EQ(c, nullptr);
  EXPECT_NE(std::string(err).find("env.x: duplicate key 'a'"), std::string::npos) << err;
  EXPECT_EQ(svc().parse(nullptr, "{not json", nullptr, nullptr, &c, err, 8), HLR_ERR_INVALID_ARGUMENT);
  EXPECT_EQ(std::string(err).size(), 7u);  // truncated to the capacity
  Doc d(kDoc);
  EXPECT_EQ(svc().number(d.c, nullptr, nullptr), HLR_ERR_INVALID_ARGUMENT);
  EXPECT_EQ(d.error(), "the key path is NULL");
  EXPECT_EQ(svc().number(d.c, "speed", nullptr), HLR_ERR_INVALID_ARGUMENT);
  EXPECT_EQ(d.error(), "'speed': out is NULL");
  double x = 0;
  EXPECT_EQ(svc().number(nullptr, "speed", &x), HLR_ERR_INVALID_ARGUMENT);
  svc().release(nullptr);
}

TEST(HostConfig, MergesOverTheDefaultsAndRejectsUnknownKeys) {
  const char* defaults = R"({"motion": {"speed": 0.1, "turn": 2}, "name": "a"})";
  hlr_config* c = nullptr;
  char err[256] = "";
  ASSERT_EQ(svc().parse(nullptr, R"({"motion": {"speed": 0.3}})", defaults, "env.x", &c, err, sizeof err), HLR_OK) << err;
  double x = 0;
  int64_t turn = 0;
  EXPECT_EQ(svc().number(c, "motion.speed", &x), HLR_OK);
  EXPECT_EQ(x, 0.3);
  EXPECT_EQ(svc().integer(c, "motion.turn", &turn), HLR_OK);  // the default
  EXPECT_EQ(turn, 2);
  svc().release(c);
  EXPECT_EQ(svc().parse(nullptr, R"({"motion": {"sped": 1}})", defaults, "env.x", &c, err, sizeof err), HLR_ERR_INVALID_ARGUMENT);
  EXPECT_EQ(c, nullptr);
  EXPECT_EQ(std::string(err), "unknown config key 'env.x.motion.sped' (did you mean 'speed'?)");
  EXPECT_EQ(svc().parse(nullptr, "[1]", defaults, "env.x", &c, err, sizeof err), HLR_ERR_INVALID_ARGUMENT);
  EXPECT_EQ(std::string(err), "env.x: config must be a JSON object, got array");
}
