// The loader's error paths, each naming the culprit, and the registry's search path.
#include <gtest/gtest.h>

#include <cstddef>

#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "hilorl/core/components.hpp"
#include "hilorl/core/registry.hpp"

using namespace hilorl;

namespace {

const std::string kBad = BAD_DIR;
const std::string kPlugins = PLUGIN_DIR;
const std::string kTestenvs = kPlugins + "/hilorl_testenvs.so";

std::string error_of(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Loader, FileNotFound) {
  Registry r;
  std::string e = error_of([&] { r.load_file(kBad + "/missing.so"); });
  EXPECT_NE(e.find("plugin file not found"), std::string::npos) << e;
  EXPECT_NE(e.find("missing.so"), std::string::npos) << e;
}

TEST(Loader, NotAPlugin) {
  Registry r;
  std::string e = error_of([&] { r.load_file(kBad + "/test_no_entry.so"); });
  EXPECT_NE(e.find("not a hilorl plugin"), std::string::npos) << e;
  EXPECT_NE(e.find("test_no_entry.so"), std::string::npos) << e;
  EXPECT_NE(e.find("hlr_plugin_entry"), std::string::npos) << e;
}

TEST(Loader, AbiMajorMismatchNamesBothVersionsAndFile) {
  Registry r;
  std::string e = error_of([&] { r.load_file(kBad + "/test_bad_abi.so"); });
  EXPECT_NE(e.find("test_bad_abi.so"), std::string::npos) << e;
  EXPECT_NE(e.find(std::to_string(HLR_ABI_VERSION_MAJOR + 1) + ".0.0"), std::string::npos) << e;
  EXPECT_NE(e.find(std::to_string(HLR_ABI_VERSION_MAJOR) + "." + std::to_string(HLR_ABI_VERSION_MINOR)), std::string::npos) << e;
  EXPECT_TRUE(r.components().empty());
}

TEST(Loader, DuplicateIdNamesBothFiles) {
  Registry r;
  r.load_file(kBad + "/test_dup_a.so");
  std::string e = error_of([&] { r.load_file(kBad + "/test_dup_b.so"); });
  EXPECT_NE(e.find("predicates.dup"), std::string::npos) << e;
  EXPECT_NE(e.find("test_dup_a.so"), std::string::npos) << e;
  EXPECT_NE(e.find("test_dup_b.so"), std::string::npos) << e;
  EXPECT_EQ(r.components().size(), 1u);
}

TEST(Loader, SameFileTwiceIsLoadedOnce) {
  Registry r;
  r.load_file(kTestenvs);
  r.load_file(kTestenvs);
  EXPECT_EQ(r.ids(HLR_KIND_ENV).size(), 1u);
}

TEST(Loader, CreateFailurePassesThePluginsMessage) {
  Registry r;
  r.load_file(kTestenvs);
  std::string e = error_of([&] { Environment env(r.get("env.waypoints", HLR_KIND_ENV), R"({"speed": -1})", r.host()); });
  EXPECT_NE(e.find("cannot create 'env.waypoints'"), std::string::npos) << e;
  EXPECT_NE(e.find("env.waypoints.speed must be in (0, 1]"), std::string::npos) << e;
}

TEST(Loader, CreateFailureFromAPlainCPlugin) {
  Registry r;
  r.load_file(kBad + "/test_c_plugin.so");
  hlr_box box{sizeof(hlr_box), 0, nullptr, nullptr, nullptr};
  std::string e = error_of([&] { PredicateGenerator p(r.get("predicates.c_sign", HLR_KIND_PREDICATES), R"({"fail":true})", r.host(), box); });
  EXPECT_NE(e.find("refusing to start because 'fail' is true"), std::string::npos) << e;
}

TEST(Loader, PlainCPluginWorks) {
  Registry r;
  r.load_file(kBad + "/test_c_plugin.so");
  double low[2] = {-1, -1}, high[2] = {1, 1};
  const char* names[2] = {"a", "b"};
  hlr_box box{sizeof(hlr_box), 2, low, high, names};
  PredicateGenerator p(r.get("predicates.c_sign", HLR_KIND_PREDICATES), "", r.host(), box);
  ASSERT_EQ(p.count(), 2u);
  double obs[4] = {0.5, -0.5, -1, 1}, out[4];
  p.evaluate(2, obs, out);
  EXPECT_EQ(out[0], 1.0);
  EXPECT_EQ(out[1], 0.0);
  EXPECT_EQ(out[2], 0.0);
  EXPECT_EQ(out[3], 1.0);
  EXPECT_STREQ(p.describe(1).text, "x1 > 0");
}

TEST(Loader, ConfigThatIsNotJson) {
  Registry r;
  r.load_file(kTestenvs);
  std::string e = error_of([&] { Environment env(r.get("env.waypoints", HLR_KIND_ENV), R"({"speed": )", r.host()); });
  EXPECT_NE(e.find("env.waypoints"), std::string::npos) << e;
  EXPECT_NE(e.find("not valid JSON"), std::string::npos) << e;
}

TEST(Loader, UnknownConfigKeySuggestsClosest) {
  Registry r;
  r.load_file(kTestenvs);
  std::string e = error_of([&] { Environment env(r.get("env.waypoints", HLR_KIND_ENV), R"({"max_step": 3})", r.host()); });
  EXPECT_NE(e.find("unknown config key 'env.waypoints.max_step'"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean 'max_steps'?"), std::string::npos) << e;
}

TEST(Loader, UnknownIdListsLoadedOnes) {
  Registry r;
  r.load_file(kTestenvs);
  std::string e = error_of([&] { r.get("env.nope", HLR_KIND_ENV); });
  EXPECT_NE(e.find("env.nope"), std::string::npos) << e;
  EXPECT_NE(e.find("env.waypoints"), std::string::npos) << e;
  e = error_of([&] { r.get("env.waypoints", HLR_KIND_POLICY); });
  EXPECT_NE(e.find("is a env, not a policy"), std::string::npos) << e;
}

TEST(SearchPath, EnvironmentVariableThenDefaultFolderNeverCwd) {
  setenv("HILORL_PLUGIN_PATH", (kBad + "::" + kBad).c_str(), 1);
  auto path = Registry::search_path();
  unsetenv("HILORL_PLUGIN_PATH");
  ASSERT_GE(path.size(), 2u);
  EXPECT_EQ(path[0], kBad);
  EXPECT_EQ(path[1], kBad);  // an empty element is skipped, not read as "."
  for (const auto& p : path) EXPECT_NE(p, "") << "the current directory must not be searched";
  // The test binary lives in <build>/bin, so the build's plugin folder is the default.
  bool has_default = false;
  for (const auto& p : path) has_default |= p == std::filesystem::weakly_canonical(kPlugins).string();
  EXPECT_TRUE(has_default);
}

TEST(SearchPath, DefaultFindsTheShippedPlugins) {
  Registry r;
  r.load_search_path();
  EXPECT_NE(r.find("env.waypoints"), nullptr);
}

namespace {

hlr_status no_create(const char*, const hlr_host*, void**, char*, uint32_t) { return HLR_ERR_UNSUPPORTED; }
const int kApi = 0;

// A valid descriptor in memory, to be damaged one field at a time.
struct Descriptor {
  hlr_component components[2] = {
      {sizeof(hlr_component), HLR_KIND_ENV, "env.a", "A.", "{}", &no_create, &kApi},
      {sizeof(hlr_component), HLR_KIND_POLICY, "policy.b", "B.", "{}", &no_create, &kApi}};
  const char* docs[2] = {nullptr, nullptr};
  hlr_plugin entry{sizeof(hlr_plugin), HLR_ABI_VERSION_INIT, "mem", "0.1.0", nullptr, nullptr, 2, nullptr, nullptr};
  bool no_table = false;
  std::string check() {
    entry.components = no_table ? nullptr : components;  // set here: a copy's points at its own
    entry.config_docs = docs;
    return error_of([&] { check_plugin_entry(entry, "mem.so"); });
  }
};

}  // namespace

TEST(PluginEntry, ConfigDocsNameOnlyKeysOfTheDefaults) {
  Descriptor d;
  d.components[0].default_config_json = R"({"speed": 1, "motion": {"gain": 2}})";
  d.docs[0] = R"({"speed": "m/s", "motion.gain": "per metre"})";
  EXPECT_EQ(d.check(), "");
  d.docs[0] = R"({"sped": "m/s"})";
  EXPECT_EQ(d.check(), "plugin mem.so: the config docs of component 'env.a' name 'sped', which is not a key of its default config");
  d.docs[0] = R"({"motion": "an object"})";  // a nested object is documented by its keys
  EXPECT_NE(d.check().find("name 'motion', which is not a key"), std::string::npos) << d.check();
  d.docs[0] = R"({"speed": 3})";
  EXPECT_EQ(d.check(), "plugin mem.so: the config docs of component 'env.a': the meaning of 'speed' is not a string");
  d.docs[0] = "{speed";
  EXPECT_NE(d.check().find("the config docs of component 'env.a' (or its defaults) are not valid JSON"), std::string::npos);
  // An entry of ABI 1.1 has no such field: it is not read, and the entry still loads.
  d.entry.struct_size = offsetof(hlr_plugin, config_docs);
  EXPECT_EQ(d.check(), "");
}

TEST(PluginEntry, TheLoadersChecksRunOnADescriptorInMemory) {
  EXPECT_EQ(Descriptor().check(), "");
  Descriptor d;
  d.entry.abi.major += 1;
  EXPECT_NE(d.check().find("plugin mem.so was built for hilorl ABI"), std::string::npos) << d.check();
  d = Descriptor();
  d.entry.struct_size = kPluginEntryMinSize - 4;
  EXPECT_NE(d.check().find("mem.so: malformed hlr_plugin_entry (struct_size"), std::string::npos) << d.check();
  d = Descriptor();
  d.no_table = true;
  EXPECT_NE(d.check().find("malformed hlr_plugin_entry"), std::string::npos) << d.check();
  for (int field = 0; field < 4; ++field) {
    d = Descriptor();
    hlr_component& c = d.components[1];
    if (field == 0) c.id = nullptr;
    if (field == 1) c.id = "";
    if (field == 2) c.create = nullptr;
    if (field == 3) c.api = nullptr;
    EXPECT_EQ(d.check(), "plugin mem.so: component 1 has no id, create function or api table") << field;
  }
  d = Descriptor();
  d.components[1].id = "env.a";
  EXPECT_EQ(d.check(), "component id 'env.a' appears twice in mem.so");
}

TEST(PluginEntry, TextIsUtf8AndIdsArePrintableTokens) {
  // Found by fuzz_plugin_entry: such text broke `hilorl plugins --json` with the JSON library's
  // exception ("invalid UTF-8 byte").
  Descriptor d;
  d.components[0].id = "env.\xff";
  EXPECT_EQ(d.check(), "plugin mem.so: component 0 has the id 'env.\xff', which is not printable ASCII without spaces (like 'env.highway')");
  for (const char* id : {"env a", "env.\n", "env.\x7f"}) {
    d.components[0].id = id;
    EXPECT_NE(d.check().find("is not printable ASCII"), std::string::npos) << id;
  }
  d = Descriptor();
  d.components[1].description = "caf\xc3";
  EXPECT_EQ(d.check(), "plugin mem.so: the description of component 'policy.b' is not valid UTF-8");
  d = Descriptor();
  d.entry.name = "\xc3\x28";
  EXPECT_EQ(d.check(), "plugin mem.so: its name is not valid UTF-8");
  d = Descriptor();
  d.entry.version = "1.0\x80";
  EXPECT_EQ(d.check(), "plugin mem.so: its version is not valid UTF-8");
  // UTF-8 text and NULL optional text are fine, and the listing of an accepted one writes out.
  d = Descriptor();
  d.components[0].description = "caf\xc3\xa9";
  d.entry.version = nullptr;
  EXPECT_EQ(d.check(), "");
  EXPECT_NE(component_listing(d.entry, d.components[0], "mem.so").dump().find("\"id\":\"env.a\""), std::string::npos);
}
