// A top-down SVG frame: the road around the ego (60 m behind, 140 m ahead), lane markings, every
// car as its rotated 5 x 2 m rectangle; the ego highlighted, crashed cars in red.
#include <cmath>
#include <cstdio>
#include <string>

#include "highway_sim.hpp"

namespace highway {

std::string Sim::render_svg() const {
  const double scale = 5.0, behind = 60, ahead = 140, margin = 2.0;
  const Vehicle& e = v_[0];
  const double x0 = e.x - behind;
  const double road_w = cfg_.lanes_count * cfg_.lane_width;
  const double W = (behind + ahead) * scale, H = (road_w + 2 * margin) * scale + 24;
  const auto px = [&](double x) { return (x - x0) * scale; };
  const auto py = [&](double y) { return (y + cfg_.lane_width / 2 + margin) * scale; };
  std::string s;
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" height=\"%.0f\" viewBox=\"0 0 %.0f %.0f\">\n", W,
                H, W, H);
  s += buf;
  std::snprintf(buf, sizeof buf, "<rect x=\"0\" y=\"0\" width=\"%.0f\" height=\"%.0f\" fill=\"#6a8f4e\"/>\n", W, H);
  s += buf;
  std::snprintf(buf, sizeof buf, "<rect x=\"0\" y=\"%.2f\" width=\"%.0f\" height=\"%.2f\" fill=\"#555\"/>\n",
                py(-cfg_.lane_width / 2), W, road_w * scale);
  s += buf;
  for (int32_t l = 0; l <= cfg_.lanes_count; ++l) {
    const double y = py(l * cfg_.lane_width - cfg_.lane_width / 2);
    const bool edge = l == 0 || l == cfg_.lanes_count;
    std::snprintf(buf, sizeof buf, "<line x1=\"0\" y1=\"%.2f\" x2=\"%.0f\" y2=\"%.2f\" stroke=\"#fff\" stroke-width=\"%s\"%s/>\n",
                  y, W, y, edge ? "2" : "1", edge ? "" : " stroke-dasharray=\"15,15\"");
    s += buf;
  }
  for (size_t i = 0; i < v_.size(); ++i) {
    const Vehicle& c = v_[i];
    if (c.x < x0 - 10 || c.x > e.x + ahead + 10) continue;
    const char* fill = c.is_ego ? "#f2c200" : (c.crashed ? "#d62728" : "#4a7fd6");
    if (c.is_ego && c.crashed) fill = "#ff7f0e";
    std::snprintf(buf, sizeof buf,
                  "<rect x=\"%.2f\" y=\"%.2f\" width=\"%.2f\" height=\"%.2f\" fill=\"%s\" stroke=\"%s\" stroke-width=\"%s\" "
                  "transform=\"rotate(%.3f %.2f %.2f)\"><title>%s%zu v=%.1f m/s lane %d</title></rect>\n",
                  px(c.x - k::kLength / 2), py(c.y - k::kWidth / 2), k::kLength * scale, k::kWidth * scale, fill,
                  c.is_ego ? "#000" : "#222", c.is_ego ? "2" : "0.5", c.heading * 180 / 3.14159265358979323846, px(c.x),
                  py(c.y), c.is_ego ? "ego " : "car ", i, c.speed, c.lane);
    s += buf;
  }
  std::snprintf(buf, sizeof buf,
                "<text x=\"6\" y=\"%.0f\" font-family=\"monospace\" font-size=\"14\" fill=\"#fff\">step %u  t=%.1f s  "
                "speed %.1f m/s  lane %d  target lane %d%s</text>\n</svg>\n",
                H - 6, steps_, time_, e.speed, e.lane, start_lane_, crashed_ ? "  CRASHED" : "");
  s += buf;
  return s;
}

}  // namespace highway
