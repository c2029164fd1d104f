#include "lamina/run/study.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>

#include "lamina/analysis/damage_metrics.hpp"
#include "lamina/core/clock.hpp"
#include "lamina/core/error.hpp"
#include "lamina/damage/chang_chang.hpp"
#include "lamina/io/atomic_file.hpp"
#include "lamina/io/json_path.hpp"
#include "lamina/io/xy_plot.hpp"
#include "lamina/parallel/communicator.hpp"
#include "lamina/run/report.hpp"
#include "lamina/run/study_members.hpp"
#include "lamina/setup/case_reader.hpp"
#include "lamina/setup/case_writer.hpp"

namespace lamina {
namespace {

using json = nlohmann::json;

// Short for the members' numbers (run/study_members.hpp).
double number(const json& j, std::initializer_list<const char*> path, double fallback = NAN) {
  return json_number(j, path, fallback);
}

}  // namespace

std::vector<double> parse_velocities(const std::string& text) {
  std::vector<double> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    try {
      std::size_t used = 0;
      const double v = std::stod(item, &used);
      if (used != item.size() || !(v > 0.0) || !std::isfinite(v)) throw std::invalid_argument(item);
      out.push_back(v);
    } catch (const std::exception&) {
      throw InputError(
          fmt::format("--velocities: \"{}\" is not a positive speed in m/s; expected "
                      "a list such as 217,344,485,600,885",
                      item));
    }
  }
  if (out.empty())
    throw InputError("--velocities: expected a list of speeds in m/s such as 217,344,600");
  return out;
}

bool run_sweep(const std::filesystem::path& case_file, const SweepOptions& options) {
  // On several MPI ranks each member runs on all of them (docs/parallel.md)
  // and rank 0 writes the study's own files.
  const Communicator world = Communicator::world();
  if (world.root()) ensure_directory(options.out);
  world.barrier();
  std::vector<json> summaries;
  bool all = true;
  // The progress names the member and gives the whole study's time left,
  // from the mean wall time of the members run so far.
  double member_seconds = 0.0;
  std::size_t members_run = 0;
  for (std::size_t k = 0; k < options.velocities.size(); ++k) {
    const double v = options.velocities[k];
    std::vector<std::string> sets = options.sets;
    sets.push_back(fmt::format("projectile.velocity={}", v));
    Case c = read_case(case_file, sets);
    c.run.name = fmt::format("{}-{}", c.run.name, velocity_folder(v));
    const std::filesystem::path dir = options.out / velocity_folder(v);
    if (member_done(dir, c)) {
      if (!options.run.quiet)
        std::fprintf(stderr, "sweep: %g m/s already done in %s\n", v, dir.c_str());
    } else {
      if (!options.run.quiet)
        std::fprintf(stderr, "sweep: running %g m/s into %s\n", v, dir.c_str());
      RunOptions run = options.run;
      run.out = dir;
      const StudyProgress study{
          .label =
              fmt::format("{} {}/{}, {:g} m/s", options.study, k + 1, options.velocities.size(), v),
          .members_after = options.velocities.size() - k - 1,
          .seconds_per_member =
              members_run > 0 ? member_seconds / static_cast<double>(members_run) : 0.0};
      run.study = &study;
      const auto start = std::chrono::steady_clock::now();
      const RunResult r = run_simulation(c, run);
      member_seconds += seconds_since(start);
      ++members_run;
      if (r.status != RunStatus::completed) {
        if (world.root())
          std::fprintf(stderr, "sweep: %g m/s did not complete: %s\n", v, r.message.c_str());
        all = false;
        if (r.status == RunStatus::interrupted) break;
      }
    }
    if (auto s = read_json(dir / "summary.json")) summaries.push_back(*s);
  }
  if (!world.root()) return all;

  // One row per velocity: the damage numbers of docs/outputs.md.
  std::string csv =
      "velocity_m_s,status,residual_velocity_m_s,perforated,penetration_depth_mm,"
      "fiber_tension,fiber_compression,matrix_cracking,matrix_crushing,delamination,"
      "delaminated_area_mm2";
  std::size_t interfaces = 0;
  for (const auto& s : summaries)
    if (s.contains("damage") && s["damage"].contains("interfaces"))
      interfaces = std::max(interfaces, s["damage"]["interfaces"].size());
  for (std::size_t k = 0; k < interfaces; ++k)
    csv +=
        fmt::format(",interface{0}_area_mm2,interface{0}_extent_x_mm,interface{0}_extent_y_mm", k);
  csv +=
      ",front_matrix_extent_x_mm,front_matrix_extent_y_mm,front_fiber_broken,front_matrix_cracks"
      ",back_matrix_extent_x_mm,back_matrix_extent_y_mm,back_fiber_broken,back_matrix_cracks"
      ",crater_depth_mm,crater_width_mm,energy_balance_error,wall_seconds\n";
  XySeries area{"delaminated area (all interfaces)", {}, {}}, residual{"residual velocity", {}, {}};
  std::vector<XySeries> per_interface(interfaces);
  for (const auto& s : summaries) {
    const double v = -number(s, {"projectile", "initial_velocity"});
    csv += fmt::format("{:g},{},{:.6g},{:g},{:.6g}", v, s.value("status", "?"),
                       number(s, {"projectile", "residual_velocity"}),
                       number(s, {"projectile", "perforated"}),
                       number(s, {"projectile", "penetration_depth_mm"}));
    for (const char* mode : {"fiber_tension", "fiber_compression", "matrix_cracking",
                             "matrix_crushing", "delamination"})
      csv += fmt::format(",{:g}", number(s, {"damage", "counts", mode}));
    csv += fmt::format(",{:.6g}", total_delaminated_area(s, 0.0));
    for (std::size_t k = 0; k < interfaces; ++k) {
      const json* i = nullptr;
      if (s.contains("damage") && s["damage"].contains("interfaces") &&
          k < s["damage"]["interfaces"].size())
        i = &s["damage"]["interfaces"][k];
      csv += i ? fmt::format(",{:.6g},{:.6g},{:.6g}", i->value("area_mm2", NAN),
                             i->value("extent_x_mm", NAN), i->value("extent_y_mm", NAN))
               : ",,,";
      if (i) {
        per_interface[k].label = fmt::format("interface {}", i->value("name", std::to_string(k)));
        per_interface[k].x.push_back(v);
        per_interface[k].y.push_back(i->value("area_mm2", NAN));
      }
    }
    for (const char* face : {"front_face", "back_face"})
      for (const char* key :
           {"matrix_extent_x_mm", "matrix_extent_y_mm", "fiber_broken", "matrix_cracks"})
        csv += fmt::format(",{:.6g}", number(s, {"damage", face, key}));
    csv +=
        fmt::format(",{:.6g},{:.6g},{:.6g},{:.6g}\n", number(s, {"damage", "crater", "depth_mm"}),
                    number(s, {"damage", "crater", "width_mm"}),
                    number(s, {"energy_balance_error"}), number(s, {"wall_seconds"}));
    area.x.push_back(v);
    area.y.push_back(total_delaminated_area(s, 0.0));
    residual.x.push_back(v);
    residual.y.push_back(number(s, {"projectile", "residual_velocity"}));
  }
  write_file_atomically(options.out / "sweep.csv", csv);
  XyPlot area_plot{"Delaminated area against impact velocity",
                   "impact velocity (m/s)",
                   "delaminated area, whole plate (mm2)",
                   {area}};
  for (auto& s : per_interface)
    if (!s.x.empty()) area_plot.series.push_back(s);
  write_xy_plot(area_plot, options.out / "delamination_area.png");
  write_xy_plot({"Residual velocity against impact velocity",
                 "impact velocity (m/s)",
                 "projectile velocity into the plate at the end (m/s)",
                 {residual}},
                options.out / "residual_velocity.png");
  write_study_report(options.out);
  return all;
}

namespace {

// The thresholds of the findings (docs/validation.md, "How each finding is
// judged", gives the reasons at length).

// The paper's ball (section 2): a 1.5 mm steel sphere. "Beneath the impact
// point" is within its radius of the axis, "small" no more than its section.
constexpr double ball_diameter_mm = 1.5;
// Finding 2: a main front-face component holds at least this share of the
// face's matrix-damaged cells. With the quarter symmetry a crack off the mirror
// planes appears four times (at most a quarter of the damage each), so the
// share must admit a quarter and less; a tenth keeps every component that
// carries a visible part of the damage and lets no scatter of islands decide.
constexpr double main_share = 0.10;
constexpr double along_fibre_deg = 15.0;  // finding 2: the axis within 15 degrees of x
constexpr double slender_ratio = 2.0;     // finding 2: length > 2 x width
constexpr double straight_deg = 10.0;     // finding 10: back-face cracks within 10 degrees of x
// Finding 6: a real patch has at least one cell whose 8 lattice neighbours are
// delaminated too, so at least 3 x 3 cells; a smaller one is all edge, one
// particle's failure and the neighbours it pulled along.
constexpr std::size_t real_patch_cells = 9;
constexpr double upper_onset_by_s = 0.4e-6;  // finding 6: Fig. 6a, 0.4 us after contact

// The shape of one component (damage_metrics.hpp, DamageComponent), NaN when
// a key is missing.
struct Shape {
  double cells = NAN, angle = NAN, length = NAN, width = NAN, extent_x = NAN, extent_y = NAN,
         distance = NAN, centroid_x = NAN, centroid_y = NAN;
};

Shape shape(const json& c) {
  return {number(c, {"cells"}),       number(c, {"angle_deg"}),     number(c, {"length_mm"}),
          number(c, {"width_mm"}),    number(c, {"extent_x_mm"}),   number(c, {"extent_y_mm"}),
          number(c, {"distance_mm"}), number(c, {"centroid_x_mm"}), number(c, {"centroid_y_mm"})};
}

std::vector<Shape> shapes(const json& list) {
  std::vector<Shape> out;
  if (list.is_array())
    for (const auto& c : list) out.push_back(shape(c));
  return out;
}

const json& interface_at(const json& s, std::size_t k) {
  static const json null_json;
  const json& list = json_at(s, {"damage", "interfaces"});
  return list.is_array() && k < list.size() ? list[k] : null_json;
}

// A value for validation.json: NaN (a missing key) as null.
nlohmann::ordered_json value(double x) {
  return std::isfinite(x) ? nlohmann::ordered_json(x) : nlohmann::ordered_json(nullptr);
}

}  // namespace

std::vector<Finding> judge_findings(const std::filesystem::path& series) {
  std::map<double, json> s;
  for (double v : validation_velocities) {
    auto summary = read_json(series / velocity_folder(v) / "summary.json");
    if (!summary)
      throw IoError(fmt::format("{}: no summary of the {:g} m/s run", series.string(), v));
    s[v] = std::move(*summary);
  }
  std::vector<Finding> out;
  auto add = [&](std::string name, std::string measured, bool pass, nlohmann::ordered_json values) {
    out.push_back({static_cast<int>(out.size()) + 1, std::move(name), std::move(measured), pass,
                   std::move(values)});
  };
  auto crater_radius = [&](double v) {
    return 0.5 * std::max(number(s[v], {"damage", "crater", "width_mm"}),
                          number(s[v], {"damage", "crater", "width_y_mm"}));
  };

  // 1. A crater with fibre breaks in the top ply (Figs. 5, 6), at every
  // velocity: a crater (its width is 0 when the depth is under dp / 10) whose
  // largest front-face fibre-break patch reaches into it.
  {
    bool pass = true;
    std::string text;
    nlohmann::ordered_json values = nlohmann::ordered_json::array();
    for (double v : validation_velocities) {
      const double depth = number(s[v], {"damage", "crater", "depth_mm"}), r = crater_radius(v);
      const double broken = number(s[v], {"damage", "front_face", "fiber_broken"});
      const auto patches = shapes(json_at(s[v], {"damage", "front_face", "fiber_components"}));
      const double reach = patches.empty() ? NAN : patches.front().distance;
      const bool ok = r > 0 && broken > 0 && reach <= r;
      pass = pass && ok;
      text +=
          fmt::format("{}{:g} m/s: {:.2f} mm deep, {:.2f} mm wide, {:g} broken, nearest {:.2f} mm",
                      text.empty() ? "" : "; ", v, depth, 2 * r, broken, reach);
      values.push_back({{"velocity", v},
                        {"crater_depth_mm", value(depth)},
                        {"crater_radius_mm", value(r)},
                        {"fiber_broken", value(broken)},
                        {"largest_patch_distance_mm", value(reach)},
                        {"pass", ok}});
    }
    add("a crater with fibre breaks in the top ply at every velocity", text, pass, values);
  }

  // 2. Front-face matrix crushing and cracking starting at the crater's edges
  // and running along the fibres, x (Fig. 5): every main component (a share
  // main_share of the face's matrix-damaged cells) slender along x and within
  // one spacing of the crater's rim.
  {
    const auto parts = shapes(json_at(s[600], {"damage", "front_face", "matrix_components"}));
    const double dp = number(s[600], {"damage", "spacing_mm"}), r = crater_radius(600);
    double total = 0;
    for (const Shape& p : parts) total += p.cells;
    bool pass = r > 0 && std::isfinite(dp);
    std::size_t mains = 0;
    std::string text;
    nlohmann::ordered_json list = nlohmann::ordered_json::array();
    for (const Shape& p : parts) {
      if (!(p.cells >= static_cast<double>(crack_min_cells) && p.cells >= main_share * total))
        continue;
      ++mains;
      const bool ok = std::abs(p.angle) <= along_fibre_deg && p.length > slender_ratio * p.width &&
                      p.distance <= r + dp;
      pass = pass && ok;
      text +=
          fmt::format("{}{:g} cells at {:.0f} deg, {:.2f} x {:.2f} mm, {:.2f} mm from the axis",
                      text.empty() ? "" : "; ", p.cells, p.angle, p.length, p.width, p.distance);
      list.push_back({{"cells", p.cells},
                      {"angle_deg", value(p.angle)},
                      {"length_mm", value(p.length)},
                      {"width_mm", value(p.width)},
                      {"distance_mm", value(p.distance)},
                      {"pass", ok}});
    }
    pass = pass && mains > 0;
    add("front-face matrix damage starting at the crater's edges and running along the fibres (x) "
        "at 600 m/s",
        fmt::format("{} main of {} components ({:g} cells), crater radius {:.2f} mm: {}", mains,
                    parts.size(), total, r, text.empty() ? "none" : text),
        pass,
        {{"components", parts.size()},
         {"matrix_cells", total},
         {"crater_radius_mm", value(r)},
         {"main", list}});
  }

  // 3. A single back-face crack and no back-face fibre breaks at 344 m/s.
  {
    const double cracks = number(s[344], {"damage", "back_face", "matrix_cracks_with_axis"});
    const double islands = number(s[344], {"damage", "back_face", "matrix_cracks"});
    const double fibres = number(s[344], {"damage", "back_face", "fiber_broken"});
    add("a single back-face matrix crack and no back-face fibre breaks at 344 m/s",
        fmt::format(
            "{:g} cracks of {} cells or more ({:g} components), {:g} broken fibre particles",
            cracks, crack_min_cells, islands, fibres),
        cracks == 1 && fibres == 0,
        {{"cracks", value(cracks)},
         {"components", value(islands)},
         {"fiber_broken", value(fibres)}});
  }

  // 4. Multiple back-face matrix cracks at 600 m/s and above.
  {
    bool pass = true;
    std::string text;
    nlohmann::ordered_json values;
    for (double v : {600.0, 618.0, 885.0}) {
      const double cracks = number(s[v], {"damage", "back_face", "matrix_cracks_with_axis"});
      pass = pass && cracks >= 2;
      text += fmt::format("{}{:g} at {:g} m/s", text.empty() ? "" : ", ", cracks, v);
      values[fmt::format("cracks_{:g}", v)] = value(cracks);
    }
    add("multiple back-face matrix cracks at 600 m/s and above",
        text + " (cracks of 3 cells or more)", pass, values);
  }

  // 5. Back-face fibre breaks: none at 344 m/s, small beneath the impact point
  // at 618 m/s (the broken area no more than the ball's section, its largest
  // patch reaching within the ball's radius of the axis), more at 885 m/s.
  {
    const double f344 = number(s[344], {"damage", "back_face", "fiber_broken"});
    const double f618 = number(s[618], {"damage", "back_face", "fiber_broken"});
    const double f885 = number(s[885], {"damage", "back_face", "fiber_broken"});
    const double dp = number(s[618], {"damage", "spacing_mm"});
    const double area = f618 * dp * dp,
                 section = std::numbers::pi * 0.25 * ball_diameter_mm * ball_diameter_mm;
    const auto patches = shapes(json_at(s[618], {"damage", "back_face", "fiber_components"}));
    const double reach = patches.empty() ? NAN : patches.front().distance;
    const bool pass =
        f344 == 0 && f618 > 0 && area <= section && reach <= 0.5 * ball_diameter_mm && f885 > f618;
    add("back-face fibre breaks none at 344 m/s, small beneath the impact point at 618 m/s, more "
        "at "
        "885 m/s",
        fmt::format(
            "{:g} at 344 m/s; {:g} at 618 m/s ({:.2f} mm2 against the ball's {:.2f}, largest "
            "patch {:.2f} mm from the axis); {:g} at 885 m/s",
            f344, f618, area, section, reach, f885),
        pass,
        {{"fiber_broken_344", value(f344)},
         {"fiber_broken_618", value(f618)},
         {"area_618_mm2", value(area)},
         {"ball_section_mm2", section},
         {"largest_patch_distance_618_mm", value(reach)},
         {"fiber_broken_885", value(f885)}});
  }

  // 6. Both interfaces delaminated at 600 m/s, each with a real patch, the
  // upper one first and by 0.4 us after contact (Fig. 6a).
  {
    const json &upper = interface_at(s[600], 0), &lower = interface_at(s[600], 1);
    const double cu = number(upper, {"largest_patch", "cells"}),
                 cl = number(lower, {"largest_patch", "cells"});
    const double tu = number(upper, {"onset_after_contact_s"}),
                 tl = number(lower, {"onset_after_contact_s"});
    const bool pass = cu >= static_cast<double>(real_patch_cells) &&
                      cl >= static_cast<double>(real_patch_cells) && tu < tl &&
                      tu <= upper_onset_by_s * (1.0 + 1e-6);
    add("both interfaces delaminated at 600 m/s, the upper one first",
        fmt::format(
            "largest patches {:g} and {:g} cells (at least {} each), onsets {:.3f} and {:.3f} us "
            "after contact (the upper first, by {:.1f} us)",
            cu, cl, real_patch_cells, tu * 1e6, tl * 1e6, upper_onset_by_s * 1e6),
        pass,
        {{"upper_largest_patch_cells", value(cu)},
         {"lower_largest_patch_cells", value(cl)},
         {"upper_onset_after_contact_s", value(tu)},
         {"lower_onset_after_contact_s", value(tl)}});
  }

  // 7. More delamination in the P-section (y = 0) than in the N-section
  // (x = 0), Fig. 6: the delaminated length counted cell by cell, summed over
  // the interfaces.
  {
    const double p = number(s[600], {"damage", "sections", "p_length_mm"});
    const double n = number(s[600], {"damage", "sections", "n_length_mm"});
    add("delamination larger in the P-section (y = 0) than in the N-section (x = 0) at 600 m/s",
        fmt::format("P {:.2f} mm, N {:.2f} mm of delaminated length (both interfaces)", p, n),
        p > n, {{"p_length_mm", value(p)}, {"n_length_mm", value(n)}});
  }

  // 8. Fig. 8b, c on the largest patches at 600 m/s: the upper longer along y
  // (extent and major axis) and reaching farther in y than the lower, the
  // lower longer along x.
  {
    const Shape u = shape(json_at(interface_at(s[600], 0), {"largest_patch"}));
    const Shape l = shape(json_at(interface_at(s[600], 1), {"largest_patch"}));
    const bool pass = u.extent_y > u.extent_x && std::abs(u.angle) > 45.0 &&
                      u.extent_y > l.extent_y && l.extent_x > l.extent_y &&
                      std::abs(l.angle) < 45.0;
    add("upper (0/90) delamination longer along y and reaching farther in y than the lower one, "
        "lower (90/0) longer along x, at 600 m/s",
        fmt::format(
            "largest patches: upper x {:.2f} by y {:.2f} mm, axis {:.0f} deg; lower x {:.2f} by "
            "y {:.2f} mm, axis {:.0f} deg",
            u.extent_x, u.extent_y, u.angle, l.extent_x, l.extent_y, l.angle),
        pass,
        {{"upper_extent_x_mm", value(u.extent_x)},
         {"upper_extent_y_mm", value(u.extent_y)},
         {"upper_angle_deg", value(u.angle)},
         {"lower_extent_x_mm", value(l.extent_x)},
         {"lower_extent_y_mm", value(l.extent_y)},
         {"lower_angle_deg", value(l.angle)}});
  }

  // 9. Shear terms dominant only for delamination (Fig. 7), at 600 m/s.
  {
    bool pass = true;
    std::string text;
    nlohmann::ordered_json values;
    for (int m = 0; m < damage_mode_count; ++m) {
      const std::string mode(damage_mode_name(m));
      const double share = number(s[600], {"damage", "shear_share_at_onset", mode.c_str()});
      pass = pass && (damage_mode_flag(m) == delamination ? share > 0.5 : share < 0.5);
      text += fmt::format("{}{} {:.2f}", text.empty() ? "" : ", ", mode, share);
      values[mode] = value(share);
    }
    add("shear terms dominant only for delamination at 600 m/s",
        "median shear share at onset " + text, pass, values);
  }

  // 10. Better than the paper, whose coarse model shows oblique back-face
  // cracks at 885 m/s: every back-face crack along x.
  {
    const auto parts = shapes(json_at(s[885], {"damage", "back_face", "matrix_components"}));
    double worst = 0;
    std::size_t cracks = 0;
    bool pass = json_at(s[885], {"damage", "back_face", "matrix_components"}).is_array();
    for (const Shape& p : parts) {
      if (!(p.cells >= static_cast<double>(crack_min_cells))) continue;
      ++cracks;
      worst = std::max(worst, std::abs(p.angle));
      pass = pass && std::abs(p.angle) <= straight_deg;
    }
    add("no oblique back-face matrix cracks at 885 m/s (better than the paper)",
        fmt::format(
            "{} cracks of {} cells or more, the largest angle from x {:.1f} deg (at most {:g})",
            cracks, crack_min_cells, worst, straight_deg),
        pass, {{"cracks", cracks}, {"largest_angle_deg", worst}});
  }

  // 11. (extra) Delaminated area growing with velocity.
  {
    std::vector<double> a;
    for (double v : {344.0, 485.0, 600.0, 885.0}) a.push_back(total_delaminated_area(s[v], 0.0));
    add("delaminated area growing with velocity (344 < 485 < 600 < 885 m/s)",
        fmt::format("{:.2f}, {:.2f}, {:.2f}, {:.2f} mm2", a[0], a[1], a[2], a[3]),
        a[0] < a[1] && a[1] < a[2] && a[2] < a[3],
        {{"area_344_mm2", a[0]},
         {"area_485_mm2", a[1]},
         {"area_600_mm2", a[2]},
         {"area_885_mm2", a[3]}});
  }
  return out;
}

// The findings judged from the members' summaries, printed and written.
static bool validate_and_write(const ValidateOptions& options);

bool run_validate(const ValidateOptions& options) {
  if (options.resolution != "coarse" && options.resolution != "paper")
    throw InputError(
        fmt::format("--resolution: \"{}\" is not \"coarse\" or \"paper\"", options.resolution));
  const std::string stem = options.resolution == "coarse" ? "paper-coarse-" : "paper-";
  const std::filesystem::path base = options.cases / (stem + "600.toml");
  if (!std::filesystem::exists(base))
    throw InputError(
        fmt::format("{}: the validation case is missing (--cases names the folder "
                    "of the paper's cases)",
                    base.string()));
  SweepOptions sweep;
  sweep.out = options.out;
  sweep.velocities = validation_velocities;
  sweep.run = options.run;
  sweep.study = "validate";
  const bool complete = run_sweep(base, sweep);
  if (!complete) return false;
  // Rank 0 judges the findings from the members' summaries and tells the
  // others the verdict (the exit code of every rank).
  const Communicator world = Communicator::world();
  if (world.distributed()) {
    std::string verdict(1, '0');
    if (world.root() && validate_and_write(options)) verdict[0] = '1';
    world.broadcast(verdict);
    return verdict[0] == '1';
  }
  return validate_and_write(options);
}

static bool validate_and_write(const ValidateOptions& options) {
  const std::vector<Finding> findings = judge_findings(options.out);
  bool all = true;
  std::string report;
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (const auto& f : findings) {
    const std::string line =
        fmt::format("{}  {}: {}", f.pass ? "PASS" : "FAIL", f.name, f.measured);
    std::printf("%s\n", line.c_str());
    report += line + "\n";
    all = all && f.pass;
    list.push_back({{"number", f.number},
                    {"name", f.name},
                    {"pass", f.pass},
                    {"measured", f.values},
                    {"text", f.measured}});
  }
  write_file_atomically(options.out / "validation.txt", report);
  nlohmann::ordered_json j;
  j["resolution"] = options.resolution;
  j["velocities"] = validation_velocities;
  j["all_pass"] = all;
  j["findings"] = std::move(list);
  write_file_atomically(options.out / "validation.json", j.dump(2) + "\n");
  write_study_report(options.out);  // again, now with the findings
  return all;
}

}  // namespace lamina
