// `hilorl describe`: every shipped component is described from itself, with every config key and,
// for an environment, every observation feature; known values pin what the fields mean.
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "hilorl/core/describe.hpp"
#include "hilorl/core/error.hpp"

using namespace hilorl;
using json = nlohmann::json;

namespace {

Registry& shipped() {
  static Registry reg = [] {
    Registry r;
    r.load_path(PLUGIN_DIR);
    return r;
  }();
  return reg;
}

// The key paths of a config object, nested objects walked (an empty object is a key itself).
void key_paths(const json& obj, const std::string& prefix, std::set<std::string>& out) {
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    const std::string key = prefix.empty() ? it.key() : prefix + "." + it.key();
    if (it.value().is_object() && !it.value().empty())
      key_paths(it.value(), key, out);
    else
      out.insert(key);
  }
}

}  // namespace

TEST(Describe, EveryShippedComponentWithEveryConfigKeyAndObservationFeature) {
  const Registry& reg = shipped();
  ASSERT_GE(reg.components().size(), 10u);
  for (const auto& rec : reg.components()) {
    const std::string id = rec.component->id;
    const json d = describe_component(reg, id);
    EXPECT_EQ(d["id"], id);
    EXPECT_EQ(d["file"], rec.library->path()) << id;
    std::set<std::string> want, got;
    key_paths(json::parse(rec.component->default_config_json), "", want);
    for (const auto& k : d["config"]) {
      got.insert(k["key"].get<std::string>());
      EXPECT_FALSE(k["type"].get<std::string>().empty()) << id;
      // Every shipped component says what each of its keys means.
      EXPECT_FALSE(k.value("meaning", "").empty()) << id << ": " << k["key"];
    }
    EXPECT_EQ(got, want) << id;
    const std::string text = describe_text(d);
    for (const auto& k : want) EXPECT_NE(text.find(k), std::string::npos) << id << ": " << k;
    if (rec.component->kind != HLR_KIND_ENV) continue;
    ASSERT_TRUE(d.contains("observation")) << id;
    EXPECT_FALSE(d["observation"].empty()) << id;
    for (const char* space : {"observation", "action"})
      for (const auto& f : d[space]) {
        EXPECT_FALSE(f["name"].get<std::string>().empty()) << id;
        EXPECT_NE(text.find(f["name"].get<std::string>()), std::string::npos) << id;
        // Every shipped environment says what each feature means.
        EXPECT_FALSE(f.value("meaning", "").empty()) << id << ": " << space << " " << f["name"];
      }
    EXPECT_FALSE(d["action"].empty()) << id;
  }
}

TEST(Describe, KnownValuesOfHighwayAndTheWaypointsPredicates) {
  const json h = describe_component(shipped(), "env.highway");
  EXPECT_EQ(h["kind"], "env");
  EXPECT_EQ(h["observation"][6]["name"], "ahead_x");
  EXPECT_EQ(h["observation"][6]["low"], -40.0);
  EXPECT_EQ(h["observation"][7]["high"], "inf");  // infinite bounds as strings (JSON has no infinity)
  EXPECT_NE(h["observation"][6]["meaning"].get<std::string>().find("+perception_distance / 5 (+40 by default)"), std::string::npos);
  EXPECT_EQ(h["action"][1]["name"], "steering");
  ASSERT_EQ(h["skills"].size(), 4u);
  EXPECT_EQ(h["skills"][2]["name"], "merge_left");
  EXPECT_TRUE(h["initiation_sets"].get<bool>());
  ASSERT_EQ(h["default_predicates"].size(), 1u);
  EXPECT_EQ(h["default_predicates"][0]["id"], "predicates.interval");
  EXPECT_TRUE(h["default_predicates"][0]["config"].contains("predicates"));
  bool success_marked = false;
  for (const auto& m : h["metrics"]) success_marked |= m["name"] == "success" && m["success"].get<bool>();
  EXPECT_TRUE(success_marked);
  bool found = false;
  for (const auto& k : h["config"])
    if (k["key"] == "vehicles_count") {
      found = true;
      EXPECT_EQ(k["default"], 50);
      EXPECT_EQ(k["type"], "integer >= 0");
    }
  EXPECT_TRUE(found);
  // The config given is the one described: the kinematics observation is normalised to [-1, 1].
  const json h2 = describe_component(shipped(), "env.highway", {R"({"observation": "kinematics"})", "", ""});
  EXPECT_EQ(h2["observation"][6]["low"], -1.0);

  const json p = describe_component(shipped(), "predicates.interval", {"env-default", "env.waypoints", ""});
  EXPECT_EQ(p["bound_to"], "env.waypoints");
  ASSERT_EQ(p["predicates"].size(), 5u);
  EXPECT_EQ(p["predicates"][0]["text"], "d_a in [0, 0.15)");
  EXPECT_EQ(p["predicates"][0]["sources"], json::array({"d_a"}));
  EXPECT_EQ(p["predicates"][4]["sources"], json::array({"visited_a"}));
}

TEST(Describe, ErrorsNameWhatIsWrong) {
  auto error_of = [](const std::string& id, const DescribeOptions& o) -> std::string {
    try {
      describe_component(shipped(), id, o);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(error_of("env.nope", {}), "no component 'env.nope' is loaded (`hilorl plugins` lists them)");
  EXPECT_NE(error_of("env.highway", {R"({"lanes": 3})", "", ""}).find("unknown config key"), std::string::npos);
  EXPECT_NE(error_of("predicates.interval", {"env-default", "env.nope", ""}).find("env.nope"), std::string::npos);
}
