// make_fixture DIR [--graphviz]: write the fixture run directory and its report
// (DIR/report.html), for the HTML and browser checks. --graphviz draws the automaton figure from
// the fixture's automaton.json the way a synthesis does (automaton_dot, then Graphviz's dot) and
// lists in DIR/expected_texts.txt the state and rule texts the rendered page must show.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "fixture.hpp"
#include "hilorl/core/automaton.hpp"

namespace {

void draw_with_graphviz(const std::string& dir) {
  const std::string a = dir + "/automaton/automaton";
  std::ifstream in(a + ".json");
  const nlohmann::json j = nlohmann::json::parse(in);
  std::ofstream(a + ".dot") << hilorl::automaton_dot(j, "fixture: 3 states");
  const std::string cmd = "dot -Tsvg '" + a + ".dot' -o '" + a + ".svg'";
  if (std::system(cmd.c_str()) != 0) throw std::runtime_error("Graphviz's dot failed (is the Debian package graphviz installed?)");
  std::ofstream out(dir + "/expected_texts.txt");
  for (const auto& s : j["states"]) {
    out << "q" << s["id"].dump() << "\n";
    for (const auto& r : s["decision_list"]["rules"]) out << r["text"].get<std::string>() << "\n" << r["formula"].get<std::string>() << "\n";
  }
}

}  // namespace

int main(int argc, char** argv) {
  const bool graphviz = argc == 3 && std::string(argv[2]) == "--graphviz";
  if (argc != 2 && !graphviz) {
    std::fprintf(stderr, "usage: make_fixture DIR [--graphviz]\n");
    return 2;
  }
  try {
    hilorl::test::write_fixture_run(argv[1]);
    if (graphviz) draw_with_graphviz(argv[1]);
    std::printf("%s\n", hilorl::write_report(argv[1], hilorl::test::fixture_frames()).c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "make_fixture: %s\n", e.what());
    return 1;
  }
  return 0;
}
