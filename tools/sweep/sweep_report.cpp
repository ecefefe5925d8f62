#include "tools/sweep/sweep_report.h"

#include <algorithm>
#include <cmath>
#include <set>

#include <fmt/core.h>

#include "ir/error.h"
#include "tools/report.h"
#include "tools/svg_line_chart.h"
#include "tools/svg_palette.h"
#include "tools/svg_writer.h"
#include "tools/sweep/results_file.h"

namespace sweep {
namespace {

bool feasible(const nlohmann::json& line) {
  return !line.contains("error") && line.contains("latency_us") && line.contains("hardware_mj") &&
         line.contains("chips");
}

std::string value_text(const nlohmann::json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number_float()) return fmt::format("{:g}", v.get<double>());
  return v.dump();
}

// "mesh_width=8, placer=anneal"
std::string values_text(const nlohmann::json& values) {
  std::string out;
  for (const auto& [k, v] : values.items()) out += (out.empty() ? "" : ", ") + k + "=" + value_text(v);
  return out;
}

std::vector<std::string> axis_keys(const SweepResults& r) {
  std::vector<std::string> keys;
  if (r.spec.contains("axes") && r.spec["axes"].is_object())
    for (const auto& [k, v] : r.spec["axes"].items()) keys.push_back(k);
  return keys;
}

// The window of the plot: 60 px left for the y ticks, 170 px right for the legend.
constexpr double kWidthPx = 760, kPlotHeightPx = 400;
constexpr double kLeftPx = 80, kRightPx = 170, kTitlePx = 22, kNotePx = 15, kBottomPx = 50;
constexpr int kTicks = 5;

}  // namespace

SweepResults load_sweep_results(const std::string& path) {
  // The points' count is not known before the header is read: any index is taken.
  const ResultsFile file = read_results(path, INT64_MAX);
  SweepResults out;
  out.spec = file.spec;
  for (const auto& [index, line] : file.lines) out.points[index] = nlohmann::json::parse(line);
  return out;
}

std::vector<FrontPoint> sweep_front(const SweepResults& results) {
  std::vector<Objectives> objectives;
  for (const auto& [index, line] : results.points)
    if (feasible(line))
      objectives.push_back({index, {line["latency_us"].get<double>(),
                                    line["hardware_mj"].get<double>(),
                                    line["chips"].get<double>()}});
  return pareto_front(std::move(objectives));
}

std::string front_table(const SweepResults& results, const std::vector<FrontPoint>& front,
                        const std::map<int64_t, nlohmann::json>& times) {
  const std::vector<std::string> axes = axis_keys(results);
  std::vector<std::string> header{"point"};
  header.insert(header.end(), axes.begin(), axes.end());
  for (const char* h : {"chips used", "tiles", "latency us", "hardware mJ", "paper mJ", "packet-hops",
                        "peak link flits", "compile s", "equal points"})
    header.push_back(h);
  tools::Table table(header);
  for (const FrontPoint& f : front) {
    const nlohmann::json& p = results.points.at(f.index);
    std::vector<std::string> row{std::to_string(f.index)};
    for (const std::string& k : axes)
      row.push_back(p["values"].contains(k) ? value_text(p["values"][k]) : "");
    row.push_back(std::to_string(p["chips"].get<int64_t>()));
    row.push_back(std::to_string(p.value("tiles", int64_t{0})));
    row.push_back(fmt::format("{:.1f}", p["latency_us"].get<double>()));
    row.push_back(fmt::format("{:.4g}", p["hardware_mj"].get<double>()));
    row.push_back(fmt::format("{:.4g}", p.value("paper_mj", 0.0)));
    row.push_back(tools::si(p.value("packet_hops", 0.0)));
    row.push_back(tools::si(p.value("peak_link_flits", 0.0)));
    const auto t = times.find(f.index);
    row.push_back(t != times.end() && t->second.contains("compile_s")
                      ? fmt::format("{:.2f}", t->second["compile_s"].get<double>())
                      : "");
    std::string equals;
    for (int64_t e : f.equals) equals += (equals.empty() ? "" : " ") + std::to_string(e);
    row.push_back(equals);
    table.add(row);
  }
  return table.str();
}

nlohmann::json front_json(const SweepResults& results, const std::vector<FrontPoint>& front,
                          const std::map<int64_t, nlohmann::json>& times) {
  nlohmann::json out = nlohmann::json::array();
  for (const FrontPoint& f : front) {
    nlohmann::json p = results.points.at(f.index);
    p["equals"] = f.equals;
    const auto t = times.find(f.index);
    if (t != times.end())
      for (const auto& [k, v] : t->second.items())
        if (k != "index") p[k] = v;
    out.push_back(std::move(p));
  }
  return out;
}

std::string sweep_title(const SweepResults& results) {
  const nlohmann::json& spec = results.spec;
  return fmt::format("design-space sweep of {} on {}: {} points",
                     spec.value("checkpoint", std::string("?")),
                     spec.value("hw", std::string("tianjic")), results.points.size());
}

std::string render_sweep_svg(const SweepResults& results, const std::vector<FrontPoint>& front,
                             const std::string& title) {
  std::vector<int64_t> drawn;
  double x_top = 0, y_top = 0;
  std::set<int64_t> chips;
  for (const auto& [index, line] : results.points) {
    if (!feasible(line)) continue;
    drawn.push_back(index);
    x_top = std::max(x_top, line["latency_us"].get<double>());
    y_top = std::max(y_top, line["hardware_mj"].get<double>());
    chips.insert(line["chips"].get<int64_t>());
  }
  // Latencies of 0.1 s and more are drawn in ms (ticks of six digits and more read badly).
  const bool in_ms = x_top >= 1e5;
  const double x_unit = in_ms ? 1e-3 : 1.0;
  const double x_max = tools::nice_axis_top(x_top * x_unit), y_max = tools::nice_axis_top(y_top);
  std::set<int64_t> on_front;
  for (const FrontPoint& f : front) on_front.insert(f.index);
  const std::vector<std::string> notes = {
      fmt::format("{} points, {} feasible, {} on the Pareto front over (latency, hardware "
                  "energy, chips), all minimised", results.points.size(), drawn.size(),
                  front.size()),
      "ringed and joined in latency order: the front (a point off the line can be on it by "
      "using fewer chips); colour: chips"};
  const double top = kTitlePx + kNotePx * static_cast<double>(notes.size()) + 16;
  const double plot_w = kWidthPx - kLeftPx - kRightPx;
  const double height = top + kPlotHeightPx + kBottomPx;
  // px_x takes microseconds; the ticks are in the axis's unit.
  const auto px_x = [&](double us) {
    return kLeftPx + std::clamp(us * x_unit / x_max, 0.0, 1.0) * plot_w;
  };
  const auto px_y = [&](double y) {
    return top + kPlotHeightPx - std::clamp(y / y_max, 0.0, 1.0) * kPlotHeightPx;
  };
  const int64_t least = chips.empty() ? 1 : *chips.begin();
  const int64_t most = chips.empty() ? 1 : *chips.rbegin();
  const auto colour = [&](int64_t c) {
    return tools::heat_colour(tools::log_scale_position(static_cast<double>(c),
                                                        static_cast<double>(least),
                                                        static_cast<double>(most)));
  };
  tools::SvgWriter svg(kWidthPx, height);
  svg.leaf("rect", {{"width", "100%"}, {"height", "100%"}, {"fill", "#ffffff"}});
  svg.open("g", {{"id", "sweep"}, {"class", "chart"}, {"font-family", "sans-serif"},
                 {"font-size", "12"}});
  tools::draw_chart_heading(svg, title, notes, kLeftPx, 0, kTitlePx, kNotePx);
  svg.open("g", {{"class", "axes"}, {"stroke", "#999999"}});
  for (int i = 0; i <= kTicks; ++i) {
    const double fx = x_max * i / kTicks, fy = y_max * i / kTicks;
    svg.leaf("line", {{"x1", tools::svg_number(px_x(fx / x_unit))}, {"y1", tools::svg_number(top)},
                      {"x2", tools::svg_number(px_x(fx / x_unit))},
                      {"y2", tools::svg_number(top + kPlotHeightPx)},
                      {"stroke", i == 0 ? "#333333" : "#e6e6e6"}});
    svg.leaf("line", {{"x1", tools::svg_number(kLeftPx)}, {"y1", tools::svg_number(px_y(fy))},
                      {"x2", tools::svg_number(kLeftPx + plot_w)},
                      {"y2", tools::svg_number(px_y(fy))},
                      {"stroke", i == 0 ? "#333333" : "#e6e6e6"}});
  }
  svg.close();
  svg.open("g", {{"class", "ticks"}, {"fill", "#333333"}});
  for (int i = 0; i <= kTicks; ++i) {
    const double fx = x_max * i / kTicks, fy = y_max * i / kTicks;
    svg.text("text", {{"x", tools::svg_number(px_x(fx / x_unit))},
                      {"y", tools::svg_number(top + kPlotHeightPx + 16)},
                      {"text-anchor", "middle"}},
             fmt::format("{:g}", fx));
    svg.text("text", {{"x", tools::svg_number(kLeftPx - 6)}, {"y", tools::svg_number(px_y(fy) + 4)},
                      {"text-anchor", "end"}},
             fmt::format("{:g}", fy));
  }
  svg.text("text", {{"x", tools::svg_number(kLeftPx + plot_w / 2)},
                    {"y", tools::svg_number(top + kPlotHeightPx + 38)}, {"text-anchor", "middle"}},
           in_ms ? "latency per chunk (ms)" : "latency per chunk (us)");
  const std::string y_label_y = tools::svg_number(top + kPlotHeightPx / 2);
  svg.text("text", {{"x", "16"}, {"y", y_label_y}, {"text-anchor", "middle"},
                    {"transform", "rotate(-90 16 " + y_label_y + ")"}},
           "hardware energy estimate (mJ)");
  svg.close();
  // The front, joined in its order (latency ascending), under the points.
  std::string line_points;
  for (const FrontPoint& f : front) {
    const nlohmann::json& p = results.points.at(f.index);
    line_points += (line_points.empty() ? "" : " ") +
                   tools::svg_number(px_x(p["latency_us"].get<double>())) + "," +
                   tools::svg_number(px_y(p["hardware_mj"].get<double>()));
  }
  svg.leaf("polyline", {{"class", "front"}, {"points", line_points}, {"fill", "none"},
                        {"stroke", "#222222"}, {"stroke-width", "1.5"},
                        {"stroke-dasharray", "4 3"}});
  svg.open("g", {{"class", "points"}});
  for (int64_t index : drawn) {
    const nlohmann::json& p = results.points.at(index);
    const bool front_point = on_front.count(index) > 0;
    const int64_t c = p["chips"].get<int64_t>();
    svg.with_title(
        "circle",
        {{"cx", tools::svg_number(px_x(p["latency_us"].get<double>()))},
         {"cy", tools::svg_number(px_y(p["hardware_mj"].get<double>()))},
         {"r", front_point ? "5" : "3.5"}, {"fill", colour(c)},
         {"stroke", front_point ? "#000000" : "none"}, {"stroke-width", "1.5"},
         {"data-index", std::to_string(index)}, {"data-front", front_point ? "1" : "0"}},
        fmt::format("point {}{}: {}; {} chips, {:.1f} us, {:.4g} mJ", index,
                    front_point ? " (Pareto front)" : "", values_text(p["values"]), c,
                    p["latency_us"].get<double>(), p["hardware_mj"].get<double>()));
  }
  svg.close();
  // Legend: one swatch per chip count (at most 12, spread over the range).
  svg.open("g", {{"class", "legend"}});
  const double lx = kLeftPx + plot_w + 20;
  double ly = top + 8;
  svg.text("text", {{"x", tools::svg_number(lx)}, {"y", tools::svg_number(ly + 4)},
                    {"font-weight", "bold"}},
           "chips");
  ly += 18;
  const std::vector<int64_t> all(chips.begin(), chips.end());
  const size_t shown = std::min<size_t>(all.size(), 12);
  for (size_t i = 0; i < shown; ++i) {
    const int64_t c = all[shown < 2 ? i : i * (all.size() - 1) / (shown - 1)];
    svg.leaf("circle", {{"cx", tools::svg_number(lx + 6)}, {"cy", tools::svg_number(ly)},
                        {"r", "5"}, {"fill", colour(c)}});
    svg.text("text", {{"x", tools::svg_number(lx + 18)}, {"y", tools::svg_number(ly + 4)}},
             std::to_string(c));
    ly += 18;
  }
  svg.close();
  svg.close();
  return svg.str();
}

}  // namespace sweep
