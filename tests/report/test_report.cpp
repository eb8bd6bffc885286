// The run report from a hand-written run directory (known values in, known page content out),
// its error handling, the SVG inlining rules, and frames from a real environment.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "fixture.hpp"
#include "hilorl/core/error.hpp"
#include "hilorl/core/report.hpp"
#include "hilorl/core/rng.hpp"
#include "hilorl/core/run_config.hpp"
#include "hilorl/core/trainer.hpp"
#include "hilorl/core/volley.hpp"

using namespace hilorl;
namespace fs = std::filesystem;

namespace {

std::string temp_dir(const std::string& tag) {
  auto d = fs::temp_directory_path() / ("hilorl-report-" + tag + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d.string();
}

size_t count(const std::string& hay, const std::string& needle) {
  size_t n = 0;
  for (size_t p = hay.find(needle); p != std::string::npos; p = hay.find(needle, p + 1)) ++n;
  return n;
}

std::string b64decode(const std::string& s) {
  auto val = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    return c == '+' ? 62 : c == '/' ? 63 : -1;
  };
  std::string o;
  uint32_t acc = 0;
  int bits = 0;
  for (char c : s) {
    int v = val(c);
    if (v < 0) break;
    acc = (acc << 6) | v;
    if ((bits += 6) >= 8) o += static_cast<char>((acc >> (bits -= 8)) & 0xFF);
  }
  return o;
}

void put(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

}  // namespace

TEST(Report, FixturePageHasEverySection) {
  std::string dir = temp_dir("fixture");
  test::write_fixture_run(dir);
  std::string h = build_report_html(dir, test::fixture_frames());
  EXPECT_EQ(h.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(h.find("<title>hilorl report: env.fixture</title>"), std::string::npos);
  // One plot per (stage, column with values): pretrain 1 (skill_success), planner 9, joint 10.
  EXPECT_EQ(count(h, "<svg class=\"plot\""), 20u);
  for (const char* stage : {"<h3>pretrain/go_to_a ", "<h3>planner ", "<h3>joint "}) EXPECT_NE(h.find(stage), std::string::npos) << stage;
  EXPECT_NE(h.find("(3 epochs)"), std::string::npos);
  // skill_success: (0, 0) and (100, 1) span the whole plot area, corner to corner.
  EXPECT_NE(h.find("points=\"48.0,150.0 290.0,22.0 \""), std::string::npos);
  // critic_loss has one value (joint only): a marker and no line.
  size_t crit = h.find("aria-label=\"critic_loss\"");
  ASSERT_NE(crit, std::string::npos);
  std::string crit_plot = h.substr(crit, h.find("</svg>", crit) - crit);
  EXPECT_EQ(crit_plot.find("<polyline"), std::string::npos);
  EXPECT_EQ(count(crit_plot, "<circle"), 1u);
  // Evaluation table.
  EXPECT_NE(h.find("<td>return</td><td class=\"n\">12.5</td><td class=\"n\">[11, 14]</td>"), std::string::npos);
  EXPECT_NE(h.find("<td>episode length</td><td class=\"n\">17.25</td><td class=\"n\">[16, 18.5]</td>"), std::string::npos);
  EXPECT_NE(h.find("<td>reached_b</td><td class=\"n\">0.95</td><td class=\"n\">[0.85, 1]</td>"), std::string::npos);
  EXPECT_NE(h.find("<td>go_to_a</td><td class=\"n\">0.625</td><td class=\"barcell\"><div class=\"bar\" style=\"width:62.5%\">"),
            std::string::npos);
  EXPECT_NE(h.find("<td>steps per second</td><td class=\"n\">690</td>"), std::string::npos);
  EXPECT_NE(h.find("<h3>Terminated in "), std::string::npos);
  EXPECT_NE(h.find("<td>go_to_b</td><td class=\"n\">0.97</td><td class=\"barcell\"><div class=\"bar\" style=\"width:97.0%\">"),
            std::string::npos);
  // Automaton: inlined without its XML prolog, the conditions escaped, the tables filled.
  EXPECT_NE(h.find("fixture-q2"), std::string::npos);
  EXPECT_EQ(h.find("<?xml"), std::string::npos);
  EXPECT_EQ(h.find("<!DOCTYPE svg"), std::string::npos);
  EXPECT_NE(h.find("not at &lt;a&gt; &amp; &#39;far&#39;"), std::string::npos);
  EXPECT_EQ(h.find("<a> &"), std::string::npos);
  EXPECT_NE(h.find("3 states, from 300 traces (285 accepted); unminimised 4 states"), std::string::npos);
  EXPECT_NE(h.find("<tr><td>q1</td><td>go_to_b</td><td>q2</td><td class=\"n\">285</td></tr>"), std::string::npos);
  EXPECT_NE(h.find("<td>q0</td><td>initial </td>"), std::string::npos);
  EXPECT_NE(h.find("<td>q2</td><td>accepting</td>"), std::string::npos);
  EXPECT_NE(h.find("<code>not p0</code>"), std::string::npos);
  EXPECT_NE(h.find("<td>agreement with the planner</td><td class=\"n\">0.985</td>"), std::string::npos);
  // Each state's decision list in order, in words and as a formula, with its counts; a list
  // with no rules reads "always".
  const size_t r1 = h.find("<span class=\"kw\">IF</span> <span class=\"guard\">the distance to waypoint A is less than the radius"),
               r2 = h.find("<span class=\"kw\">ELSE IF</span> <span class=\"guard\">the distance to waypoint B"),
               r3 = h.find("<span class=\"kw\">ELSE</span> <b>go_to_a</b> <span class=\"dim\">(38 / 38)</span>");
  EXPECT_NE(r1, std::string::npos);
  EXPECT_LT(r1, r2);
  EXPECT_LT(r2, r3);
  EXPECT_NE(r3, std::string::npos);
  EXPECT_NE(h.find("<code class=\"dim\">p1 AND NOT p2 AND NOT may_start(go_to_a)</code>"), std::string::npos);
  EXPECT_NE(h.find("<b>go_to_b</b> <span class=\"dim\">(12 / 11)</span>"), std::string::npos);
  EXPECT_NE(h.find("<span class=\"kw\">always</span> <b>go_to_b</b> <span class=\"dim\">(290 / 290)</span>"), std::string::npos);
  // The replay against the planner on the same episodes, with intervals and the misses marked.
  EXPECT_NE(h.find("<tr><td>return</td><td class=\"n\">12</td><td class=\"n\">[10.5, 13.5]</td><td class=\"n\">12.5</td>"
                   "<td class=\"n\">[11, 14]</td><td class=\"note\"></td></tr>"),
            std::string::npos);
  EXPECT_NE(h.find("<tr><td>reached_b</td><td class=\"n\">0.93</td><td class=\"n\">[0.86, 0.97]</td><td class=\"n\">0.97</td>"
                   "<td class=\"n\">[0.94, 0.99]</td><td class=\"note\">outside the planner's interval</td></tr>"),
            std::string::npos);
  EXPECT_NE(h.find("<td>decided by no rule</td><td class=\"n\">0</td>"), std::string::npos);
  EXPECT_NE(h.find("<summary>Unminimised automaton</summary>"), std::string::npos);
  // Frames: data-URI images that decode back to the SVG given (with the namespace added).
  EXPECT_EQ(count(h, "<img class=\"frame\" alt=\"step "), 2u);
  EXPECT_NE(h.find("<figcaption>step 0 \xC2\xB7 go_to_a</figcaption>"), std::string::npos);
  EXPECT_NE(h.find("<figcaption>step 8 (final)</figcaption>"), std::string::npos);
  size_t img = h.find("alt=\"step 8 (final)\" src=\"data:image/svg+xml;base64,");
  ASSERT_NE(img, std::string::npos);
  std::string decoded = b64decode(h.substr(h.find("base64,", img) + 7));
  EXPECT_EQ(decoded, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"50\" height=\"50\" viewBox=\"0 0 50 50\">"
                     "<circle cx=\"40\" cy=\"25\" r=\"5\" fill=\"#c33\"/></svg>");
  // Config, collapsible.
  EXPECT_NE(h.find("<details><summary>Resolved config (config.json)</summary><pre>"), std::string::npos);
  EXPECT_NE(h.find("&quot;volley&quot;: 4"), std::string::npos);
  // Offline: nothing fetched.
  EXPECT_EQ(h.find("src=\"http"), std::string::npos);
  EXPECT_EQ(h.find("<link"), std::string::npos);
  // Written where promised, same bytes.
  std::string path = write_report(dir, test::fixture_frames());
  EXPECT_EQ(path, dir + "/report.html");
  std::ifstream f(path, std::ios::binary);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(f), {}), h);
  fs::remove_all(dir);
}

TEST(Report, AbsentFilesBecomeNotes) {
  std::string dir = temp_dir("empty");
  ReportInputs in;
  in.frames_note = "No frames: because.";
  std::string h = build_report_html(dir, in);
  EXPECT_NE(h.find("No learning curves: " + dir + "/metrics.csv is absent."), std::string::npos);
  EXPECT_NE(h.find("No evaluation: " + dir + "/eval.json is absent"), std::string::npos);
  EXPECT_NE(h.find("No automaton: run `hilorl automaton --run " + dir + "`"), std::string::npos);
  EXPECT_NE(h.find("No frames: because."), std::string::npos);
  EXPECT_NE(h.find("No config: "), std::string::npos);
  EXPECT_EQ(h.find("<svg"), std::string::npos);
  // automaton.json without a figure: the tables and a note about the figure.
  test::write_fixture_run(dir);
  fs::remove(dir + "/automaton/automaton.svg");
  h = build_report_html(dir, in);
  EXPECT_NE(h.find("No automaton figure: " + dir + "/automaton/automaton.svg is absent"), std::string::npos);
  EXPECT_NE(h.find("<table class=\"states\">"), std::string::npos);
  EXPECT_THROW(write_report(dir + "/nope", in), Error);
  fs::remove_all(dir);
}

TEST(Report, MalformedFilesNameTheCulprit) {
  std::string dir = temp_dir("bad");
  test::write_fixture_run(dir);
  auto message = [&] {
    try {
      build_report_html(dir, {});
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  std::string csv = "stage,epoch,env_steps,episodes,mean_return\nplanner,1,10,1,0.5\nplanner,2,20,2,abc\n";
  put(dir + "/metrics.csv", csv);
  EXPECT_NE(message().find("metrics.csv line 3 column 'mean_return': 'abc' is not a number"), std::string::npos) << message();
  put(dir + "/metrics.csv", "stage,epoch,env_steps,episodes,mean_return\nplanner,1,10,1\n");
  EXPECT_NE(message().find("metrics.csv line 2: 4 cells, the header has 5"), std::string::npos) << message();
  put(dir + "/metrics.csv", "stage,epoch,episodes\n");
  EXPECT_NE(message().find("metrics.csv: no 'env_steps' column"), std::string::npos) << message();
  put(dir + "/metrics.csv", csv.substr(0, csv.rfind("planner,2")));
  put(dir + "/eval.json", "{\"episodes\": 3,");
  EXPECT_NE(message().find("eval.json: not valid JSON"), std::string::npos) << message();
  put(dir + "/eval.json", R"({"episodes": 3, "mean_return": {"mean": 1, "ci95": [0]}, "mean_length": {"mean": 1}})");
  EXPECT_NE(message().find("eval.json: 'mean_return.ci95' is not [low, high]"), std::string::npos) << message();
  fs::remove_all(dir);
}

TEST(Report, InlineSvgRules) {
  EXPECT_EQ(inline_svg("<?xml version=\"1.0\"?>\n<!-- c -->\n<svg xmlns=\"http://www.w3.org/2000/svg\"><g/></svg>\n", "x"),
            "<svg xmlns=\"http://www.w3.org/2000/svg\"><g/></svg>");
  EXPECT_EQ(inline_svg("<svg width=\"3\"></svg>", "x"), "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"3\"></svg>");
  // Text that merely mentions "on" is fine; handlers and scripts are not.
  EXPECT_NO_THROW(inline_svg("<svg><text x=\"1\">turn on=now</text></svg>", "x"));
  try {
    inline_svg("<svg><rect onload=\"alert(1)\"/></svg>", "frame 3");
    FAIL() << "an event attribute was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("frame 3"), std::string::npos);
  }
  EXPECT_THROW(inline_svg("<svg><script>alert(1)</script></svg>", "x"), Error);
  EXPECT_THROW(inline_svg("<svg><image href=\"https://example.com/a.png\"/></svg>", "x"), Error);
  EXPECT_THROW(inline_svg("<html>no svg</html>", "x"), Error);
  EXPECT_EQ(html_escape("a<b>&\"'"), "a&lt;b&gt;&amp;&quot;&#39;");
  EXPECT_EQ(split_csv_line("a,,b\r"), (std::vector<std::string>{"a", "", "b"}));
}

// Frames of a real environment: an untrained hierarchy on env.waypoints (the episode runs to its
// step limit, so frames are spread over a known length).
TEST(Report, FramesSpreadOverOneEvaluationEpisode) {
  Registry reg;
  reg.load_search_path();
  TrainOptions o;
  o.config = resolve_run_config("env.waypoints", "", {"seed=0"});
  o.out_dir = temp_dir("frames");
  Trainer t(reg, o);
  const VolleyParams vp = VolleyParams::from(o.config);
  const uint64_t seed = Rng::derive(0, 999);
  auto frames = render_episode_frames(t.hierarchy(), vp, seed, 6);
  ASSERT_EQ(frames.size(), 6u);
  EXPECT_EQ(frames.front().step, 0u);
  EXPECT_TRUE(frames.back().option.empty());  // the final state
  for (size_t i = 0; i < frames.size(); ++i) {
    EXPECT_NE(frames[i].svg.find("<svg"), std::string::npos);
    if (i + 1 < frames.size()) {
      EXPECT_FALSE(frames[i].option.empty());
      EXPECT_EQ(frames[i].step % vp.volley, 0u);
    }
    if (i) {
      EXPECT_GT(frames[i].step, frames[i - 1].step);
    }
  }
  // The final frame is at the episode's length, the same episode as a plain evaluation run.
  Episode ep = run_volley_episode(t.hierarchy(), t.hierarchy().master(), seed, VolleyMode::evaluate, vp);
  EXPECT_EQ(frames.back().step, ep.length);
  // Deterministic for the seed; the agent moves between the first and the last frame.
  auto again = render_episode_frames(t.hierarchy(), vp, seed, 6);
  ASSERT_EQ(again.size(), frames.size());
  for (size_t i = 0; i < frames.size(); ++i) EXPECT_EQ(again[i].svg, frames[i].svg);
  EXPECT_NE(frames.front().svg, frames.back().svg);
  EXPECT_TRUE(render_episode_frames(t.hierarchy(), vp, seed, 0).empty());
  ASSERT_EQ(render_episode_frames(t.hierarchy(), vp, seed, 1).size(), 1u);
  // They go into the page.
  ReportInputs in;
  in.frames = frames;
  std::string h = build_report_html(o.out_dir, in);
  EXPECT_EQ(count(h, "<img class=\"frame\""), 6u);
  fs::remove_all(o.out_dir);
}

TEST(Report, AxisTicksAreRoundNumbers) {
  std::string dir = temp_dir("ticks");
  put(dir + "/metrics.csv", "stage,epoch,env_steps,episodes,mean_return\nplanner,1,20000,1,0\nplanner,2,30000,2,1\n");
  std::string h = build_report_html(dir, {});
  // x: 20000..30000 in steps of 5000, shown as thousands; y: 0..1 in steps of 0.5 (gridlines).
  for (const char* t : {">20k</text>", ">25k</text>", ">30k</text>", ">0.5</text>", ">1</text>"})
    EXPECT_NE(h.find(t), std::string::npos) << t;
  EXPECT_EQ(count(h, "class=\"grid\""), 3u);
  EXPECT_NE(h.find("(2 epochs)"), std::string::npos);
  fs::remove_all(dir);
}
