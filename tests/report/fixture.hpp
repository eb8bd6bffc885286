// A small run directory written by hand: every file the report reads, with known values.
#pragma once

#include <string>

#include "hilorl/core/report.hpp"

namespace hilorl::test {

// Writes config.json, metrics.csv, eval.json and automaton/{automaton.json, automaton.svg,
// automaton_unminimised.json, automaton_unminimised.svg, replay.json} into dir (created).
void write_fixture_run(const std::string& dir);
// Two hand-made frames (a red dot moving right).
ReportInputs fixture_frames();

}  // namespace hilorl::test
