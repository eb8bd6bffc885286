// Config documents are parsed strictly at every entry point (a component's config inside a
// plugin and in the host, the run config file, --set values, a run directory's config.json),
// and every error names the problem and where without echoing more than an excerpt of the input.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include "hilorl/core/components.hpp"
#include "hilorl/core/error.hpp"
#include "hilorl/core/run_config.hpp"
#include "hilorl/cpp/config.hpp"

using namespace hilorl;
namespace fs = std::filesystem;

namespace {

// The message of what `fn` throws (any std::exception), "" when it throws nothing.
std::string error_of(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

#define EXPECT_CONTAINS(text, part) EXPECT_NE((text).find(part), std::string::npos) << (text)

const char* const kDefaults = R"({"lr": 0.1, "hidden": [64], "sub": {"k": 1, "j": 2}, "free": {}})";

// Each of the three entry points, on the same document.
std::string sdk_error(const std::string& text) {
  return error_of([&] { sdk::Config c(text, kDefaults, "x.comp"); });
}
std::string host_error(const std::string& text) {
  static const hlr_component comp{sizeof(hlr_component), HLR_KIND_ENV, "x.comp", "", kDefaults, nullptr, nullptr};
  return error_of([&] { resolve_config(comp, text); });
}
std::string run_error(const std::string& text) {
  return error_of([&] { resolve_run_config("env.waypoints", text, {}, "my.json"); });
}

std::string nested(size_t levels, const std::string& open, const std::string& close) {
  std::string s;
  for (size_t i = 0; i < levels; ++i) s += open;
  s += "1";
  for (size_t i = 0; i < levels; ++i) s += close;
  return s;
}

std::string temp_file(const std::string& name, const std::string& text) {
  const fs::path p = fs::temp_directory_path() / ("hilorl-config-test-" + name);
  std::ofstream(p, std::ios::binary) << text;
  return p.string();
}

}  // namespace

TEST(ConfigParse, DeepNestingIsRejectedWithAShortMessage) {
  // 100,000 levels used to overflow the stack while the error message echoed the value.
  for (const auto& doc : {"{\"free\": " + nested(100000, "[", "]") + "}",
                          "{\"free\": " + nested(100000, "{\"a\": ", "}") + "}", nested(50000, "[", "]")}) {
    for (const std::string& e : {sdk_error(doc), host_error(doc), run_error(doc)}) {
      EXPECT_CONTAINS(e, "nested deeper than 64 levels");
      EXPECT_LT(e.size(), 500u) << e.substr(0, 500);
    }
  }
  const std::string set = "env.config=" + nested(100000, "[", "]");
  const std::string e = error_of([&] { resolve_run_config("env.waypoints", "", {set}); });
  EXPECT_CONTAINS(e, "--set 'env.config': nested deeper than 64 levels");
  EXPECT_LT(e.size(), 500u);
  // The limit itself is accepted: 64 levels, the document's own object being the first.
  EXPECT_NO_THROW(sdk::parse_config("{\"free\": " + nested(62, "[", "]") + "}", "x"));
  EXPECT_CONTAINS(error_of([] { sdk::parse_config("{\"free\": " + nested(64, "[", "]") + "}", "x"); }),
                  "at 'free[0][0][0]");
}

TEST(ConfigParse, DuplicateKeysAreErrorsNamingTheKey) {
  EXPECT_CONTAINS(sdk_error(R"({"lr": 1, "lr": 2})"), "x.comp: config: duplicate key 'lr'");
  EXPECT_CONTAINS(host_error(R"({"sub": {"k": 1, "k": 2}})"), "duplicate key 'sub.k'");
  EXPECT_CONTAINS(run_error(R"({"ppo": {"lr": 0.1}, "ppo": {"lr": 0.2}})"), "my.json: duplicate key 'ppo'");
  EXPECT_CONTAINS(run_error(R"({"env": {"config": {"l": [0, {"a": 1, "a": 2}]}}})"), "duplicate key 'env.config.l[1].a'");
  EXPECT_CONTAINS(error_of([] { resolve_run_config("env.waypoints", "", {R"(env.config={"a": 1, "a": 1})"}); }),
                  "--set 'env.config': duplicate key 'a'");
  // The same key in different objects is fine.
  EXPECT_NO_THROW(sdk::Config(R"({"sub": {"k": 3}, "free": {"k": 4, "m": {"k": 5}}})", kDefaults, "x"));
}

TEST(ConfigParse, NulByteIsAnErrorNamingItsOffset) {
  const std::string doc = std::string("{\"lr\": 0.5}") + '\0' + "garbage";
  for (const std::string& e : {sdk_error(doc), host_error(doc), run_error(doc)})
    EXPECT_CONTAINS(e, "NUL byte at byte offset 11");
  const std::string file = temp_file("nul.json", doc);
  EXPECT_CONTAINS(error_of([&] { read_config_json(file); }), file + ": NUL byte at byte offset 11");
}

TEST(ConfigParse, NumberOutOfRangeNamesTheKeyAndValue) {
  EXPECT_CONTAINS(sdk_error(R"({"lr": 1e400})"), "x.comp: config: the number at 'lr' is out of range");
  EXPECT_CONTAINS(host_error(R"({"hidden": [1, -2e999]})"), "the number at 'hidden[1]' is out of range (beyond +-1.8e308): -2e999");
  const std::string e = run_error(R"({"ppo": {"lr": 1e400}})");
  EXPECT_CONTAINS(e, "my.json: the number at 'ppo.lr' is out of range");
  EXPECT_CONTAINS(e, "1e400");
  EXPECT_EQ(e.find("json.exception"), std::string::npos) << e;
  EXPECT_CONTAINS(error_of([] { resolve_run_config("env.waypoints", "", {"ppo.lr=1e400"}); }),
                  "--set 'ppo.lr': the number at the top level is out of range (beyond +-1.8e308): 1e400");
  // The host's check says it is the user's config, not the plugin's defaults.
  EXPECT_EQ(host_error(R"({"lr": 1e400})").find("default config"), std::string::npos);
}

TEST(ConfigParse, EmptyConfigFileIsAnError) {
  for (const char* text : {"", " \n\t\n"}) {
    const std::string file = temp_file("empty.json", text);
    EXPECT_EQ(error_of([&] { read_config_file(file); }), "config file " + file + " is empty");
    EXPECT_EQ(error_of([&] { read_config_json(file); }), "config file " + file + " is empty");
  }
  EXPECT_CONTAINS(error_of([] { read_config_file("/nonexistent/x.json"); }), "cannot read config file /nonexistent/x.json");
}

TEST(ConfigParse, ErrorsEchoOnlyAnExcerptOfTheInput) {
  const std::string big(100000, 'z');
  // A syntax error after a long token, an unknown long key, a long value of the wrong kind.
  for (const std::string& e : {sdk_error("{\"lr\": \"" + big + "\u0001\"}"), run_error("{\"" + big + "\": 1}"),
                               sdk_error("{\"" + big + "\": 1}"), run_error("{\"volley\": [\"" + big + "\"]}"),
                               error_of([&] { resolve_run_config("env.waypoints", "", {"pretrain.steps=" + big}); })}) {
    EXPECT_FALSE(e.empty());
    EXPECT_LT(e.size(), 600u) << e.substr(0, 600);
    EXPECT_CONTAINS(e, "...");
  }
  EXPECT_CONTAINS(sdk_error("{\"lr\": tru}"), "x.comp: config: not valid JSON (in 'lr', byte 11)");
  // Control characters in an echoed key are written out, not printed raw.
  EXPECT_CONTAINS(run_error("{\"a\\u0007b\": 1}"), "'config.a\\x07b'");
}

TEST(ConfigParse, SetValueMustBeTextAndEnvIdAString) {
  EXPECT_EQ(error_of([] { resolve_run_config("", "", {"env.config.name=\xff\xfe"}); }),
            "--set 'env.config.name=\xff\xfe': not valid UTF-8 text");
  // The key path too (found by fuzz_config: writing the config out threw the JSON library's error).
  EXPECT_EQ(error_of([] { resolve_run_config("env.waypoints", "", {"env.config.x\x9b=[1,2]"}); }),
            "--set 'env.config.x\x9b=[1,2]': not valid UTF-8 text");
  EXPECT_EQ(error_of([] { resolve_run_config("", R"({"env": {"id": 5}})", {}); }),
            "config key 'config.env.id': expected a string, got 5");
  EXPECT_EQ(error_of([] { resolve_run_config("", "", {"env.id=[1]"}); }), "config key '--set.env.id': expected a string, got [1]");
  // A plain word is still a string value.
  EXPECT_EQ(resolve_run_config("env.waypoints", "", {"ppo.ratio=collected"})["ppo"]["ratio"], "collected");
}

TEST(ConfigParse, SetKeyPathIsCheckedKeyByKey) {
  // A leading dot used to send the key-path split around in a loop, building an ever deeper value
  // (found by fuzz_config).
  EXPECT_EQ(error_of([] { resolve_run_config("env.waypoints", "", {".po.epochs=3"}); }),
            "--set '.po.epochs=3': empty key in '.po.epochs'");
  for (const char* set : {"ppo..lr=1", "ppo.lr.=1", ".=1"})
    EXPECT_CONTAINS(error_of([&] { resolve_run_config("env.waypoints", "", {set}); }), "empty key in");
  std::string deep = "env.config";
  for (int i = 0; i < 100000; ++i) deep += ".a";
  const std::string e = error_of([&] { resolve_run_config("env.waypoints", "", {deep + "=1"}); });
  EXPECT_CONTAINS(e, "the key path is deeper than 64 levels");
  EXPECT_LT(e.size(), 300u);
  EXPECT_EQ(resolve_run_config("env.waypoints", "", {"ppo.lr=0.5"})["ppo"]["lr"], 0.5);
}

TEST(ConfigParse, ExcerptCutsAtACharacterBoundary) {
  EXPECT_EQ(sdk::excerpt("short"), "short");
  EXPECT_EQ(sdk::excerpt(std::string(100, 'a'), 10), "aaaaaaaaaa...");
  EXPECT_EQ(sdk::excerpt("aaaaaaaaa\xc3\xa9zzz", 10), "aaaaaaaaa...");  // é would be split
  EXPECT_EQ(sdk::excerpt(std::string("a\0b\n", 4)), "a\\x00b\\x0a");
}

TEST(ConfigParse, PlusKeyAppendsToTheListItNames) {
  const json def = resolve_run_config("env.waypoints", "", {});
  ASSERT_EQ(def["predicates"].size(), 1u);
  // Appended to the defaults without restating them, from the file and from --set.
  json r = resolve_run_config("env.waypoints", R"({"predicates+": [{"id": "predicates.extra", "config": {"k": 1}}]})",
                              {R"(predicates+=[{"id": "predicates.more"}])"});
  ASSERT_EQ(r["predicates"].size(), 3u);
  EXPECT_EQ(r["predicates"][0], def["predicates"][0]);
  EXPECT_EQ(r["predicates"][1]["id"], "predicates.extra");
  EXPECT_EQ(r["predicates"][2]["id"], "predicates.more");
  EXPECT_FALSE(r.contains("predicates+"));  // the resolved config holds the list alone
  // Beside the list in the same document: the list replaces first, then the append.
  r = resolve_run_config("env.waypoints", R"({"predicates+": [{"id": "b"}], "predicates": [{"id": "a"}]})", {});
  ASSERT_EQ(r["predicates"].size(), 2u);
  EXPECT_EQ(r["predicates"][0]["id"], "a");
  EXPECT_EQ(r["predicates"][1]["id"], "b");
  EXPECT_EQ(run_error(R"({"predicates+": {"id": "b"}})"),
            R"(config key 'config.predicates+': expected a list to append, got {"id":"b"})");
  EXPECT_EQ(run_error(R"({"volley+": [1]})"), "config key 'config.volley+': 'volley' is not a list, so nothing can be appended to it");
  EXPECT_CONTAINS(run_error(R"({"predicate+": []})"), "unknown config key 'config.predicate+'");
}
