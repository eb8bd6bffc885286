// predicates.interval: known values, interval boundaries, batch == per-sample, and that every
// configuration error names its entry and reason.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "../common/plugin_component.hpp"

namespace {

const hilorl::ComponentRecord& comp() { return hilorl_test::component(PREDICATES_PLUGIN, "predicates.interval"); }
const hlr_predicates_api* api() { return static_cast<const hlr_predicates_api*>(comp().component->api); }

// A highway-like observation space.
const std::vector<std::string> kNames = {"x_ego", "x_ahead", "v_ego", "v_ahead", "lane", "e_ahead", "x_behind"};

struct Space {
  std::vector<double> low = std::vector<double>(kNames.size(), -1e9), high = std::vector<double>(kNames.size(), 1e9);
  std::vector<const char*> names;
  hlr_box box{};
  Space() {
    for (const auto& n : kNames) names.push_back(n.c_str());
    box = hlr_box{sizeof(hlr_box), static_cast<uint32_t>(kNames.size()), low.data(), high.data(), names.data()};
  }
};

struct Gen : hilorl_test::Instance<hlr_predicates_api> {
  explicit Gen(const std::string& cfg) : Instance(comp(), cfg) {}
  // Bind to the test space; returns the status, the message in last_error().
  hlr_status bind() {
    Space s;
    return api_->bind(self_, &s.box);
  }
  std::vector<double> eval(const std::vector<double>& obs) {
    uint32_t n = api_->count(self_);
    uint32_t batch = static_cast<uint32_t>(obs.size() / kNames.size());
    std::vector<double> out(static_cast<size_t>(batch) * n, -1);
    EXPECT_EQ(api_->evaluate(self_, batch, obs.data(), out.data()), HLR_OK);
    return out;
  }
};

const char* kHighway = R"({"predicates": [
  {"name": "dx_ahead", "transform": "x-y", "features": [1, 0], "abs": true, "edges": [0, 1, 2.5, 5, 10, "inf"]},
  {"name": "ahead_exists", "flag": 5},
  {"transform": "x-y", "features": ["v_ego", "v_ahead"], "edges": ["-inf", -0.1, 0.1, "inf"]},
  {"transform": "x+y-z", "features": [0, 2, 6], "edges": [0, 3]},
  {"transform": "x+y+z", "features": [0, 2, 6], "edges": [0, 3]},
  {"transform": "x+y", "features": [0, 2], "edges": [-1, 0, 1]},
  {"transform": "x", "features": ["lane"], "abs": true, "edges": [0.5, 1.5]}
]})";

TEST(PredicatesInterval, DefaultsAndCount) {
  EXPECT_STREQ(comp().component->default_config_json, R"({"predicates": []})");
  Gen g("{}");
  ASSERT_EQ(g.bind(), HLR_OK);
  EXPECT_EQ(api()->count(g.self()), 0u);
  Gen h(kHighway);
  ASSERT_EQ(h.bind(), HLR_OK) << h.last_error();
  EXPECT_EQ(api()->count(h.self()), 5u + 1 + 3 + 1 + 1 + 2 + 1);
}

TEST(PredicatesInterval, DescribeReadsLikeTheTables) {
  Gen g(kHighway);
  ASSERT_EQ(g.bind(), HLR_OK);
  hlr_predicate_info info{};
  info.struct_size = sizeof(info);
  ASSERT_EQ(api()->describe(g.self(), 3, &info), HLR_OK);
  EXPECT_STREQ(info.text, "|x_ahead - x_ego| in [5, 10)");
  EXPECT_STREQ(info.id, "dx_ahead[5,10)");
  ASSERT_EQ(info.source_count, 2u);
  EXPECT_EQ(info.sources[0], 1u);
  EXPECT_EQ(info.sources[1], 0u);
  ASSERT_EQ(api()->describe(g.self(), 4, &info), HLR_OK);
  EXPECT_STREQ(info.text, "|x_ahead - x_ego| in [10, inf)");
  ASSERT_EQ(api()->describe(g.self(), 5, &info), HLR_OK);
  EXPECT_STREQ(info.text, "e_ahead == 1");
  EXPECT_STREQ(info.id, "ahead_exists");
  ASSERT_EQ(api()->describe(g.self(), 6, &info), HLR_OK);
  EXPECT_STREQ(info.text, "v_ego - v_ahead in [-inf, -0.1)");
  EXPECT_STREQ(info.id, "diff(v_ego,v_ahead)[-inf,-0.1)");
  ASSERT_EQ(api()->describe(g.self(), 9, &info), HLR_OK);
  EXPECT_STREQ(info.text, "x_ego + v_ego - x_behind in [0, 3)");
  ASSERT_EQ(api()->describe(g.self(), 10, &info), HLR_OK);
  EXPECT_STREQ(info.text, "x_ego + v_ego + x_behind in [0, 3)");
  ASSERT_EQ(api()->describe(g.self(), 13, &info), HLR_OK);
  EXPECT_STREQ(info.text, "|lane| in [0.5, 1.5)");
  EXPECT_STREQ(info.id, "absx(lane)[0.5,1.5)");
  EXPECT_NE(api()->describe(g.self(), 14, &info), HLR_OK);
  EXPECT_NE(std::string(api()->last_error(g.self())).find("out of range"), std::string::npos);
}

TEST(PredicatesInterval, KnownValuesAndBoundaries) {
  Gen g(kHighway);
  ASSERT_EQ(g.bind(), HLR_OK);
  // x_ego, x_ahead, v_ego, v_ahead, lane, e_ahead, x_behind
  std::vector<double> y = g.eval({10, 15, 1, 1.05, -1, 1, 2});
  // |15 - 10| = 5 is the lower edge of [5, 10): closed on the left.
  std::vector<double> want = {0, 0, 0, 1, 0,  // dx_ahead
                              1,              // flag
                              0, 1, 0,        // v diff = -0.05 -> [-0.1, 0.1)
                              0,              // 10 + 1 - 2 = 9 not in [0, 3)
                              0,              // 13 not in [0, 3)
                              0, 0,           // 11 not in [-1, 1)
                              1};             // |-1| in [0.5, 1.5)
  EXPECT_EQ(y, want);
  y = g.eval({0, 10, 0.5, 0.5, 2, 0.4, -1});
  // |10 - 0| = 10 is the upper edge of [5, 10): open on the right -> [10, inf).
  want = {0, 0, 0, 0, 1, 0, 0, 1, 0, 1, 0, 0, 1, 0};  // 0 + 0.5 + 1 in [0, 3)
  EXPECT_EQ(y, want);
  // Below the first edge: nothing is true; the flag threshold is > 0.5.
  y = g.eval({0, 0, -0.5, 0.5, 0, 0.6, 1});
  // dx = 0 in [0, 1); v diff -1 in [-inf, -0.1); 0 - 0.5 - 1 = -1.5 below [0, 3); 0.5 in [0, 3);
  // -0.5 in [-1, 0); |0| below [0.5, 1.5).
  want = {1, 0, 0, 0, 0, 1, 1, 0, 0, 0, 1, 1, 0, 0};
  EXPECT_EQ(y, want);
}

TEST(PredicatesInterval, BatchEqualsPerSample) {
  Gen g(kHighway);
  ASSERT_EQ(g.bind(), HLR_OK);
  uint64_t s = 12345;
  std::vector<double> batch;
  for (int i = 0; i < 64 * 7; ++i) {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    batch.push_back(static_cast<double>(s >> 40) / (1u << 24) * 24 - 12);
  }
  std::vector<double> all = g.eval(batch);
  const size_t n = api()->count(g.self());
  for (size_t b = 0; b < 64; ++b) {
    std::vector<double> one(batch.begin() + b * 7, batch.begin() + (b + 1) * 7);
    std::vector<double> y = g.eval(one);
    for (size_t i = 0; i < n; ++i) ASSERT_EQ(y[i], all[b * n + i]) << "sample " << b << " predicate " << i;
    // Each binned entry is a partition where the value is covered: at most one interval true.
    double dx = y[0] + y[1] + y[2] + y[3] + y[4];
    EXPECT_EQ(dx, 1.0);
  }
}

// Every create-time error names the entry and the reason.
struct BadConfig {
  const char* config;
  const char* expect[3];
};

TEST(PredicatesInterval, CreateErrorsNameTheCulprit) {
  const BadConfig cases[] = {
      {R"({"predicates": [{"name": "a", "transform": "x*y", "features": [0, 1], "edges": [0, 1]}]})",
       {"predicates[0] ('a')", "unknown transform 'x*y'", nullptr}},
      {R"({"predicates": [{"transform": "x", "features": [0], "edges": [0, 1]}, {"name": "b", "transform": "x-y", "features": [0], "edges": [0, 1]}]})",
       {"predicates[1] ('b')", "takes 2 feature(s), got 1", nullptr}},
      {R"({"predicates": [{"name": "c", "transform": "x", "features": [0], "edges": [0, 2, 1]}]})",
       {"predicates[0] ('c')", "strictly increasing", "edges[2] = 1 is below edges[1] = 2"}},
      {R"({"predicates": [{"name": "d", "transform": "x", "features": [0], "edges": [0, 1, 1]}]})",
       {"predicates[0] ('d')", "edges[2] = 1 repeats edges[1] = 1", nullptr}},
      {R"({"predicates": [{"name": "e", "transform": "x", "features": [0], "edges": [3]}]})",
       {"predicates[0] ('e')", "at least 2", "got 1"}},
      {R"({"predicates": [{"name": "f", "transform": "x", "features": [0], "edges": []}]})",
       {"predicates[0] ('f')", "at least 2", "got 0"}},
      {R"({"predicates": [{"name": "g", "transform": "x", "features": [0], "edges": [0, "big"]}]})",
       {"predicates[0] ('g')", "edges[1] must be a number", nullptr}},
      {R"({"predicates": [{"name": "h", "transform": "x", "features": [0], "edge": [0, 1]}]})",
       {"predicates[0] ('h')", "unknown key 'edge'", nullptr}},
      {R"({"predicates": [{"name": "i", "features": [0], "edges": [0, 1]}]})",
       {"predicates[0] ('i')", "missing 'transform'", nullptr}},
      {R"({"predicates": [{"name": "j", "transform": "x", "features": [-1], "edges": [0, 1]}]})",
       {"predicates[0] ('j')", "non-negative integers or names", nullptr}},
      {R"({"predicates": [{"name": "k", "flag": 1.5}]})", {"predicates[0] ('k')", "'flag' must be", nullptr}},
      {R"({"predicates": [3]})", {"predicates[0]", "JSON object", nullptr}},
      {R"({"predicates": {}})", {"predicates.interval.predicates", "array", nullptr}},
      {R"({"predicate": []})", {"unknown config key", "did you mean 'predicates'", nullptr}},
  };
  for (const auto& c : cases) {
    const hilorl_test::CreateFailure failed = hilorl_test::create_failure<hlr_predicates_api>(comp(), c.config);
    EXPECT_NE(failed.status, HLR_OK) << c.config;
    const std::string& err = failed.message;
    for (const char* e : c.expect) {
      if (!e) continue;
      EXPECT_NE(err.find(e), std::string::npos) << "message '" << err << "' lacks '" << e << "'";
    }
  }
}

TEST(PredicatesInterval, BindErrorsNameTheCulprit) {
  struct Case {
    const char* config;
    const char* expect[2];
  } cases[] = {
      {R"({"predicates": [{"transform": "x", "features": [0], "edges": [0, 1]}, {"name": "far", "transform": "x-y", "features": [0, 7], "edges": [0, 1]}]})",
       {"predicates[1] ('far'): features[1]", "feature index 7 out of range (the observation has 7 features)"}},
      {R"({"predicates": [{"name": "who", "transform": "x", "features": ["x_nobody"], "edges": [0, 1]}]})",
       {"predicates[0] ('who'): features[0]", "unknown feature name 'x_nobody'"}},
      {R"({"predicates": [{"name": "fl", "flag": 9}]})", {"predicates[0] ('fl'): flag", "feature index 9 out of range"}},
      {R"({"predicates": [{"name": "fl", "flag": "nope"}]})", {"predicates[0] ('fl'): flag", "unknown feature name 'nope'"}},
  };
  for (const auto& c : cases) {
    Gen g(c.config);
    EXPECT_EQ(g.bind(), HLR_ERR_INVALID_ARGUMENT);
    for (const char* e : c.expect)
      EXPECT_NE(g.last_error().find(e), std::string::npos) << "message '" << g.last_error() << "' lacks '" << e << "'";
  }
}

}  // namespace
