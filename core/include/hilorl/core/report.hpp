// The run report: one self-contained HTML page (inline SVG and CSS, a few lines of inline script,
// nothing fetched) summarising a run directory: the learning curves of metrics.csv per stage, the
// evaluation table of eval.json, the automaton figure and its state conditions, the automaton
// replay, rendered environment frames of one evaluation episode, and the resolved config.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace hilorl {

class Hierarchy;      // hierarchy.hpp
class Trainer;        // trainer.hpp
struct VolleyParams;  // volley.hpp

struct ReportFrame {
  uint32_t step = 0;   // environment steps taken before this frame
  std::string option;  // the option chosen at this decision ("" for the final frame)
  std::string svg;     // the environment's render_svg()
};

struct ReportInputs {
  std::vector<ReportFrame> frames;
  std::string frames_note;  // shown instead of frames when there are none (why not)
};

// Up to `count` frames spread over one evaluation episode (deterministic decisions) from `seed`,
// taken at planner decisions, plus the final state. Empty when the environment cannot render.
// The episode is run twice (count the decisions, then render the chosen ones) so only the shown
// frames are rendered.
std::vector<ReportFrame> render_episode_frames(Hierarchy& h, const VolleyParams& p, uint64_t seed, uint32_t count);

// The HTML page for run_dir. Absent files become notes on the page; a malformed file throws an
// Error naming it.
std::string build_report_html(const std::string& run_dir, const ReportInputs& in);

// Write run_dir/report.html (atomically) and return its path.
std::string write_report(const std::string& run_dir, const ReportInputs& in);

// Write run_dir/report.html with `frames` frames of the first evaluation episode of `t` (NULL:
// no frames, with a note why) and return its path.
std::string write_run_report(Trainer* t, const std::string& run_dir, uint32_t frames);

// Helpers exposed for tests.
std::string html_escape(const std::string& s);
// One CSV line split on commas (the metrics CSV has no quoting).
std::vector<std::string> split_csv_line(const std::string& line);
// An SVG document prepared for inlining: the XML prolog, DOCTYPE and comments before <svg>
// removed, script elements and event attributes rejected (throws Error naming `what`).
std::string inline_svg(const std::string& svg, const std::string& what);

}  // namespace hilorl
