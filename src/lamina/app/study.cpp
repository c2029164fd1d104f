#include "lamina/app/study.hpp"

#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "lamina/core/error.hpp"
#include "lamina/io/atomic_file.hpp"
#include "lamina/io/case_reader.hpp"
#include "lamina/io/case_writer.hpp"
#include "lamina/io/xy_plot.hpp"

namespace lamina {
namespace {

using json = nlohmann::json;

std::string velocity_folder(double v) { return fmt::format("v{:g}", v); }

std::optional<json> read_json(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) return std::nullopt;
  try {
    return json::parse(in);
  } catch (const json::exception&) {
    return std::nullopt;  // a damaged summary: the member runs again
  }
}

// The resolved case without its first line (which names the version).
std::string case_body(const std::string& text) {
  const auto eol = text.find('\n');
  return eol == std::string::npos ? "" : text.substr(eol + 1);
}

// A member is done when it completed with exactly the case we would run now.
bool member_done(const std::filesystem::path& dir, const Case& c) {
  const auto summary = read_json(dir / "summary.json");
  if (!summary || summary->value("status", "") != "completed") return false;
  std::ifstream in(dir / "case.resolved.toml");
  if (!in) return false;
  std::stringstream text;
  text << in.rdbuf();
  // Both with a one-line header, which case_body drops.
  return case_body(text.str()) == case_body(write_case_toml(c, "resolved"));
}

double number(const json& j, std::initializer_list<const char*> path, double fallback = NAN) {
  const json* node = &j;
  for (const char* key : path) {
    if (!node->is_object() || !node->contains(key)) return fallback;
    node = &(*node)[key];
  }
  if (node->is_boolean()) return node->get<bool>() ? 1.0 : 0.0;
  return node->is_number() ? node->get<double>() : fallback;
}

double total_delaminated_area(const json& summary) {
  double area = 0.0;
  if (summary.contains("damage") && summary["damage"].contains("interfaces"))
    for (const auto& i : summary["damage"]["interfaces"]) area += i.value("area_mm2", 0.0);
  return area;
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
      throw InputError(fmt::format("--velocities: \"{}\" is not a positive speed in m/s; expected "
                                   "a list such as 217,344,485,600,885",
                                   item));
    }
  }
  if (out.empty())
    throw InputError("--velocities: expected a list of speeds in m/s such as 217,344,600");
  return out;
}

bool run_sweep(const std::filesystem::path& case_file, const SweepOptions& options) {
  ensure_directory(options.out);
  std::vector<json> summaries;
  bool all = true;
  for (double v : options.velocities) {
    std::vector<std::string> sets = options.sets;
    sets.push_back(fmt::format("projectile.velocity={}", v));
    Case c = read_case(case_file, sets);
    c.run.name = fmt::format("{}-{}", c.run.name, velocity_folder(v));
    const std::filesystem::path dir = options.out / velocity_folder(v);
    if (member_done(dir, c)) {
      if (!options.run.quiet) std::fprintf(stderr, "sweep: %g m/s already done in %s\n", v, dir.c_str());
    } else {
      if (!options.run.quiet) std::fprintf(stderr, "sweep: running %g m/s into %s\n", v, dir.c_str());
      RunOptions run = options.run;
      run.out = dir;
      const RunResult r = run_simulation(c, run);
      if (r.status != RunStatus::completed) {
        std::fprintf(stderr, "sweep: %g m/s did not complete: %s\n", v, r.message.c_str());
        all = false;
        if (r.status == RunStatus::interrupted) break;
      }
    }
    if (auto s = read_json(dir / "summary.json")) summaries.push_back(*s);
  }

  // One row per velocity: the numbers of issue 4, item 3.
  std::string csv =
      "velocity_m_s,status,residual_velocity_m_s,perforated,penetration_depth_mm,"
      "fiber_tension,fiber_compression,matrix_cracking,matrix_crushing,delamination,"
      "delaminated_area_mm2";
  std::size_t interfaces = 0;
  for (const auto& s : summaries)
    if (s.contains("damage") && s["damage"].contains("interfaces"))
      interfaces = std::max(interfaces, s["damage"]["interfaces"].size());
  for (std::size_t k = 0; k < interfaces; ++k)
    csv += fmt::format(",interface{0}_area_mm2,interface{0}_extent_x_mm,interface{0}_extent_y_mm", k);
  csv += ",front_matrix_extent_x_mm,front_matrix_extent_y_mm,front_fiber_broken,front_matrix_cracks"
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
    csv += fmt::format(",{:.6g}", total_delaminated_area(s));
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
      for (const char* key : {"matrix_extent_x_mm", "matrix_extent_y_mm", "fiber_broken", "matrix_cracks"})
        csv += fmt::format(",{:.6g}", number(s, {"damage", face, key}));
    csv += fmt::format(",{:.6g},{:.6g},{:.6g},{:.6g}\n", number(s, {"damage", "crater", "depth_mm"}),
                       number(s, {"damage", "crater", "width_mm"}),
                       number(s, {"energy_balance_error"}), number(s, {"wall_seconds"}));
    area.x.push_back(v);
    area.y.push_back(total_delaminated_area(s));
    residual.x.push_back(v);
    residual.y.push_back(number(s, {"projectile", "residual_velocity"}));
  }
  write_file_atomically(options.out / "sweep.csv", csv);
  XyPlot area_plot{"Delaminated area against impact velocity", "impact velocity (m/s)",
                   "delaminated area, whole plate (mm2)", {area}};
  for (auto& s : per_interface)
    if (!s.x.empty()) area_plot.series.push_back(s);
  write_xy_plot(area_plot, options.out / "delamination_area.png");
  write_xy_plot({"Residual velocity against impact velocity", "impact velocity (m/s)",
                 "projectile velocity into the plate at the end (m/s)", {residual}},
                options.out / "residual_velocity.png");
  return all;
}

std::vector<Finding> judge_findings(const std::filesystem::path& series) {
  auto summary = [&](double v) {
    auto s = read_json(series / velocity_folder(v) / "summary.json");
    if (!s) throw IoError(fmt::format("{}: no summary of the {} m/s run", series.string(), v));
    return *s;
  };
  const json s344 = summary(344), s600 = summary(600), s618 = summary(618), s885 = summary(885);
  auto interface = [](const json& s, std::size_t k, const char* key) {
    const auto& list = s["damage"]["interfaces"];
    return k < list.size() ? list[k].value(key, NAN) : NAN;
  };
  std::vector<Finding> out;
  auto add = [&](std::string name, std::string measured, bool pass) {
    out.push_back({std::move(name), std::move(measured), pass});
  };
  {
    const double x = interface(s600, 0, "extent_x_mm"), y = interface(s600, 0, "extent_y_mm");
    add("upper (0/90) delamination longer along y than along x at 600 m/s",
        fmt::format("extent x {:.2f} mm, y {:.2f} mm", x, y), y > x);
  }
  {
    const double x = interface(s600, 1, "extent_x_mm"), y = interface(s600, 1, "extent_y_mm");
    add("lower (90/0) delamination longer along x than along y at 600 m/s",
        fmt::format("extent x {:.2f} mm, y {:.2f} mm", x, y), x > y);
  }
  {
    const double x = number(s600, {"damage", "front_face", "matrix_extent_x_mm"});
    const double y = number(s600, {"damage", "front_face", "matrix_extent_y_mm"});
    add("front-face matrix damage longer along x than along y at 600 m/s",
        fmt::format("extent x {:.2f} mm, y {:.2f} mm", x, y), x > y);
  }
  {
    const double a0 = interface(s600, 0, "area_mm2"), a1 = interface(s600, 1, "area_mm2");
    add("delamination at both interfaces at 600 m/s",
        fmt::format("areas {:.2f} and {:.2f} mm2", a0, a1), a0 > 0 && a1 > 0);
  }
  {
    const double p = number(s600, {"damage", "sections", "p_delamination_mm"});
    const double n = number(s600, {"damage", "sections", "n_delamination_mm"});
    add("delamination larger in the P-section (y = 0) than in the N-section (x = 0) at 600 m/s",
        fmt::format("P {:.2f} mm, N {:.2f} mm of delaminated length", p, n), p > n);
  }
  {
    const double cracks = number(s344, {"damage", "back_face", "matrix_cracks"});
    const double fibres = number(s344, {"damage", "back_face", "fiber_broken"});
    add("one back-face matrix crack and no back-face fibre breaks at 344 m/s",
        fmt::format("{:g} cracks, {:g} broken fibre particles", cracks, fibres),
        cracks == 1 && fibres == 0);
  }
  {
    const double f618 = number(s618, {"damage", "back_face", "fiber_broken"});
    const double f885 = number(s885, {"damage", "back_face", "fiber_broken"});
    add("back-face fibre breaks at 618 m/s and above",
        fmt::format("{:g} at 618 m/s, {:g} at 885 m/s", f618, f885), f618 > 0 && f885 > 0);
  }
  {
    const double a = total_delaminated_area(s344), b = total_delaminated_area(s600),
                 c = total_delaminated_area(s885);
    add("delaminated area growing with velocity (344 < 600 < 885 m/s)",
        fmt::format("{:.2f}, {:.2f}, {:.2f} mm2", a, b, c), a < b && b < c);
  }
  return out;
}

bool run_validate(const ValidateOptions& options) {
  if (options.resolution != "coarse" && options.resolution != "paper")
    throw InputError(fmt::format("--resolution: \"{}\" is not \"coarse\" or \"paper\"",
                                 options.resolution));
  const std::string stem = options.resolution == "coarse" ? "paper-coarse-" : "paper-";
  const std::filesystem::path base = options.cases / (stem + "600.toml");
  if (!std::filesystem::exists(base))
    throw InputError(fmt::format("{}: the validation case is missing (--cases names the folder "
                                 "of the paper's cases)",
                                 base.string()));
  SweepOptions sweep;
  sweep.out = options.out;
  sweep.velocities = {344, 600, 618, 885};
  sweep.run = options.run;
  const bool complete = run_sweep(base, sweep);
  if (!complete) return false;
  const std::vector<Finding> findings = judge_findings(options.out);
  bool all = true;
  std::string report;
  for (const auto& f : findings) {
    const std::string line = fmt::format("{}  {}: {}", f.pass ? "PASS" : "FAIL", f.name, f.measured);
    std::printf("%s\n", line.c_str());
    report += line + "\n";
    all = all && f.pass;
  }
  write_file_atomically(options.out / "validation.txt", report);
  return all;
}

}  // namespace lamina
