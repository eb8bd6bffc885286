// The host sees one environment the same through the ABI 1.1 way (spec flags, skill fields,
// default_predicates_json, table slots) and the ABI 1.2 way (extensions), and refuses the 1.2
// build's defects with a message naming the extension.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "hilorl/core/components.hpp"
#include "hilorl/core/registry.hpp"

using namespace hilorl;

namespace {

const std::string kDir = COMPAT_DIR;

struct Loaded {
  Registry reg;
  explicit Loaded(const std::string& file) { reg.load_file(kDir + "/" + file); }
  std::unique_ptr<Environment> make(const std::string& id, const std::string& config = "{}") {
    return std::make_unique<Environment>(reg.get(id, HLR_KIND_ENV), config, reg.host());
  }
};

// Everything a caller of the wrapper can observe, played on seeded episodes.
struct Trace {
  std::vector<std::string> skills, hints;
  bool initiation, save, render;
  std::vector<double> numbers;
  std::string svg;
};

Trace trace(Environment& env) {
  Trace t;
  t.skills = env.skill_names();
  for (const PredicateHint& h : env.predicate_hints()) t.hints.push_back(h.component + " " + h.config_json);
  for (const std::string& d : env.capabilities().skill_descriptions) t.skills.push_back(d);
  t.initiation = env.has_initiation();
  t.save = env.can_save();
  t.render = env.can_render();
  double obs = 0, reward = 0;
  uint32_t done = 0, available[2] = {0, 0};
  for (uint32_t k = 0; k < env.skill_count(); ++k) {
    env.skill_reset(k, 7 + k, &obs);
    t.numbers.push_back(obs);
    for (int s = 0; s < 12; ++s) {
      const double a = k == 0 ? -1.0 : 1.0;
      const hlr_step_result r = env.step(&a, &obs);
      env.skill_status(k, &reward, &done);
      env.skill_available(available);
      t.numbers.insert(t.numbers.end(), {obs, r.reward, reward, double(done), double(available[0]), double(available[1])});
      if (r.terminated || r.truncated) break;
    }
  }
  env.reset(3, &obs);
  const std::vector<uint8_t> blob = env.save_state();
  const double a = 0.5;
  env.step(&a, &obs);
  env.restore_state(blob);
  env.step(&a, &obs);
  t.numbers.push_back(obs);
  t.svg = env.render_svg();
  return t;
}

}  // namespace

TEST(AbiCompat, A11PluginLoadsAndShowsTheSameEnvironmentAsA12One) {
  Loaded old_build("corridor_1_1.so"), new_build("corridor_1_2.so");
  auto a = old_build.make("env.c_corridor_1_1");
  auto b = new_build.make("env.c_corridor");
  EXPECT_FALSE(a->capabilities().extensions);
  EXPECT_TRUE(b->capabilities().extensions);
  const Trace ta = trace(*a), tb = trace(*b);
  EXPECT_EQ(ta.skills, (std::vector<std::string>{"go_left", "go_right", "Walk to the left end.", "Walk to the right end."}));
  EXPECT_EQ(ta.skills, tb.skills);
  ASSERT_EQ(ta.hints.size(), 1u);
  EXPECT_EQ(ta.hints[0].rfind("predicates.interval {", 0), 0u) << ta.hints[0];
  EXPECT_EQ(ta.hints, tb.hints);
  EXPECT_TRUE(ta.initiation && ta.save && ta.render);
  EXPECT_EQ(ta.initiation, tb.initiation);
  EXPECT_EQ(ta.save, tb.save);
  EXPECT_EQ(ta.render, tb.render);
  EXPECT_EQ(ta.numbers, tb.numbers);
  EXPECT_NE(ta.svg.find("<svg"), std::string::npos);
  EXPECT_EQ(ta.svg, tb.svg);
  // Above the wrapper nothing reads the 1.1 fields, whichever way the plugin was built.
  for (const auto* env : {a.get(), b.get()}) {
    EXPECT_EQ(env->spec().flags, 0u);
    EXPECT_EQ(env->spec().skill_count, 0u);
    EXPECT_EQ(env->spec().default_predicates_json, nullptr);
    ASSERT_NE(env->predicate_hint("predicates.interval"), nullptr);
    EXPECT_EQ(env->predicate_hint("predicates.fetch_expert"), nullptr);
  }
}

TEST(AbiCompat, TheHostConfigServiceReachesAPlainCPlugin) {
  Loaded l("corridor_1_2.so");
  double fast = 0, slow = 0;
  auto f = l.make("env.c_corridor", R"({"motion": {"speed": 0.3}})");
  auto s = l.make("env.c_corridor");
  f->reset(1, &fast);
  s->reset(1, &slow);
  ASSERT_EQ(fast, slow);
  const double a = 1.0;
  f->step(&a, &fast);
  s->step(&a, &slow);
  EXPECT_NEAR(fast - slow, 0.2, 1e-12);
  try {
    l.make("env.c_corridor", R"({"motion": {"speed": "fast"}})");
    FAIL() << "a string speed was accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("'motion.speed': expected a number, found a string \"fast\""), std::string::npos) << e.what();
  }
}

namespace {

std::string refusal(Loaded& l, const std::string& defect) {
  try {
    l.make("env.c_corridor", R"({"defect": ")" + defect + R"("})");
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(accepted)";
}

}  // namespace

TEST(AbiCompat, AnExtensionSmallerThanItsVersionIsRefused) {
  Loaded l("corridor_1_2.so");
  EXPECT_EQ(refusal(l, "small_extension"),
            "env.c_corridor: extension 'hilorl.env.state/1' has struct_size 12, less than the 24 bytes of its version 1");
}

TEST(AbiCompat, AnIncompleteExtensionIsRefused) {
  Loaded l("corridor_1_2.so");
  EXPECT_EQ(refusal(l, "incomplete_extension"), "env.c_corridor: extension 'hilorl.env.render-svg/1' is incomplete: its render is NULL");
}

TEST(AbiCompat, The11FieldsBesideGetExtensionAreIgnored) {
  Loaded l("corridor_1_2.so");
  auto env = l.make("env.c_corridor", R"({"defect": "both_ways"})");
  EXPECT_EQ(env->skill_count(), 2u);  // from the extension, not the spec's skill_count of 1
  ASSERT_EQ(env->predicate_hints().size(), 1u);
  EXPECT_NE(env->predicate_hints()[0].config_json.find("edges"), std::string::npos);
}

TEST(AbiCompat, UnknownExtensionIdsGiveNull) {
  Loaded l("corridor_1_2.so");
  auto env = l.make("env.c_corridor");
  for (const char* id : {"hilorl.env.skills/2", "hilorl.env.skills", "", "hilorl.host.config/1"})
    EXPECT_EQ(env->api()->get_extension(env->self(), id), nullptr) << id;
  const hlr_host* host = default_host();
  EXPECT_EQ(host->get_extension(host->ctx, "hilorl.host.config/2"), nullptr);
  EXPECT_EQ(host->get_extension(host->ctx, HLR_EXT_ENV_SKILLS), nullptr);
  EXPECT_NE(host->get_extension(host->ctx, HLR_EXT_HOST_CONFIG), nullptr);
}
