// make_fixture DIR: write the fixture run directory and its report (DIR/report.html), for the
// HTML and browser checks.
#include <cstdio>
#include <exception>

#include "fixture.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_fixture DIR\n");
    return 2;
  }
  try {
    hilorl::test::write_fixture_run(argv[1]);
    std::printf("%s\n", hilorl::write_report(argv[1], hilorl::test::fixture_frames()).c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "make_fixture: %s\n", e.what());
    return 1;
  }
  return 0;
}
