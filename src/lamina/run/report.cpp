#include "lamina/run/report.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

#include "lamina/analysis/damage_maps.hpp"
#include "lamina/core/error.hpp"
#include "lamina/damage/chang_chang.hpp"
#include "lamina/geometry/builders.hpp"
#include "lamina/geometry/layup.hpp"
#include "lamina/io/atomic_file.hpp"
#include "lamina/io/csv_reader.hpp"
#include "lamina/io/html.hpp"
#include "lamina/io/json_path.hpp"
#include "lamina/run/resource_report_css.hpp"
#include "lamina/run/resource_report_js.hpp"
#include "lamina/run/study_members.hpp"
#include "lamina/run/view_script.hpp"
#include "lamina/setup/case_reader.hpp"

namespace lamina {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

// --- what a run folder holds --------------------------------------------------

struct MapImage {
  std::string view;  // "front", "delamination_0", ...
  std::string time;  // "0.40": us after contact, as the file name has it
  fs::path file;     // absolute
};

struct RunFolder {
  fs::path dir;
  json summary;
  std::optional<Case> c;
  std::vector<MapImage> maps;
  std::vector<std::string> warnings;  // about the run, and about the folder
};

json read_json_file(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw IoError(fmt::format("{}: cannot be read", file.string()));
  try {
    return json::parse(in);
  } catch (const json::exception& e) {
    throw IoError(fmt::format("{}: not valid JSON ({})", file.string(), e.what()));
  }
}

// "maps/front_t0.40us.png" -> view "front", time "0.40".
std::optional<MapImage> map_image(const fs::path& dir, const std::string& relative) {
  const std::string stem = fs::path(relative).stem().string();
  const auto at = stem.rfind("_t");
  if (at == std::string::npos || stem.size() < at + 4 || !stem.ends_with("us")) return std::nullopt;
  return MapImage{stem.substr(0, at), stem.substr(at + 2, stem.size() - at - 4), dir / relative};
}

RunFolder read_run(const fs::path& dir) {
  RunFolder r;
  r.dir = dir;
  r.summary = read_json_file(dir / "summary.json");
  if (r.summary.contains("warnings") && r.summary["warnings"].is_array())
    for (const auto& w : r.summary["warnings"])
      if (w.is_string()) r.warnings.push_back(w.get<std::string>());
  const std::string status = r.summary.value("status", "unknown");
  if (status != "completed")
    r.warnings.push_back(fmt::format("the run did not complete ({}): {}", status,
                                     r.summary.value("message", "no message")));
  try {
    r.c = read_case(dir / "case.resolved.toml");
  } catch (const std::runtime_error& e) {  // InputError or IoError
    r.warnings.push_back(fmt::format("the resolved case could not be read: {}", e.what()));
  }
  const json* maps = nullptr;
  if (r.summary.contains("outputs") && r.summary["outputs"].contains("maps"))
    maps = &r.summary["outputs"]["maps"];
  if (maps && maps->is_array()) {
    for (const auto& m : *maps) {
      if (!m.is_string()) continue;
      auto image = map_image(dir, m.get<std::string>());
      if (!image) continue;
      if (!fs::exists(image->file)) {
        r.warnings.push_back(
            fmt::format("map {} is listed in summary.json but missing", m.get<std::string>()));
        continue;
      }
      r.maps.push_back(std::move(*image));
    }
  }
  if (r.maps.empty() && r.c && r.c->output.maps)
    r.warnings.push_back(
        "no damage maps: the run ended before the first map time after contact "
        "(output.map_times)");
  return r;
}

// --- numbers as text ----------------------------------------------------------

// A number with `digits` significant digits and its unit, or "n/a".
std::string num(const json& v, int digits = 4, std::string_view unit = "") {
  if (!v.is_number()) return "n/a";
  const double x = v.get<double>();
  std::string s = fmt::format("{:.{}g}", x, digits);
  if (!unit.empty()) s += fmt::format(" {}", unit);
  return s;
}

std::string fixed(const json& v, int decimals, std::string_view unit = "") {
  if (!v.is_number()) return "n/a";
  std::string s = fmt::format("{:.{}f}", v.get<double>(), decimals);
  if (!unit.empty()) s += fmt::format(" {}", unit);
  return s;
}

std::string percent(const json& v) {
  return v.is_number() ? fmt::format("{:.3g} %", 100.0 * v.get<double>()) : "n/a";
}

std::string yes_no(const json& v) {
  return v.is_boolean() ? (v.get<bool>() ? "yes" : "no") : "n/a";
}

std::string mm_on_page(double metres) { return fmt::format("{:g}", metres * 1e3); }

std::string duration(const json& v) {
  if (!v.is_number()) return "n/a";
  const double s = v.get<double>();
  if (s < 120.0) return fmt::format("{:.3g} s", s);
  if (s < 7200.0) return fmt::format("{:.3g} min", s / 60.0);
  return fmt::format("{:.3g} h", s / 3600.0);
}

std::string swatch(MapColour c) {
  return fmt::format(
      "<span style=\"display:inline-block;width:0.9em;height:0.9em;vertical-align:-0.1em;"
      "margin-right:0.4em;border:1px solid #888;background:#{:02x}{:02x}{:02x}\"></span>",
      c.r, c.g, c.b);
}

double velocity_of(const RunFolder& r) {
  if (r.c) return r.c->projectile.velocity;
  const json& v = json_at(r.summary, {"projectile", "initial_velocity"});
  return v.is_number() ? -v.get<double>() : NAN;
}

std::string label_of(const RunFolder& r) {
  return fmt::format("{} ({:g} m/s)", r.summary.value("case", r.dir.filename().string()),
                     velocity_of(r));
}

// A file's bytes as an img element; a missing file becomes a note.
std::string image(const fs::path& file, std::string_view alt) {
  if (!fs::exists(file))
    return fmt::format("<div class=\"missing\">{} is missing</div>", html_escape(file.string()));
  return fmt::format("<img src=\"{}\" alt=\"{}\">", data_uri("image/png", read_file(file)),
                     html_escape(alt));
}

// --- the case in words --------------------------------------------------------

std::string case_in_words(const RunFolder& r) {
  std::vector<std::pair<std::string, std::string>> rows;  // term, HTML
  if (!r.c) {
    rows.emplace_back("case", html_escape(r.summary.value("case", "?")) +
                                  " (the resolved case could not be read)");
  } else {
    const Case& c = *r.c;
    const auto plate = built_plate_size(c.target.size, c.model.spacing);
    if (c.laminate.present()) {
      std::string plies;
      try {
        const Layup layup = parse_layup(c.laminate.layup, "laminate.layup");
        plies = fmt::format(", {} plies of {} mm", layup.angles.size(),
                            mm_on_page(c.laminate.ply_thickness));
      } catch (const InputError&) {
        plies = fmt::format(", plies of {} mm", mm_on_page(c.laminate.ply_thickness));
      }
      rows.emplace_back("lay-up", html_escape(fmt::format(
                                      "{}{} ({}), {} interlayers {}", c.laminate.layup, plies,
                                      c.laminate.ply_material, c.laminate.interlayer_material,
                                      c.laminate.interlayers == InterlayerPlacement::between_angles
                                          ? "between plies of different angle"
                                          : "at every ply interface")));
    }
    if (c.target.shape == "rigid_wall")
      rows.emplace_back("target", fmt::format("a frictionless rigid wall at z = 0 ({})",
                                              to_string(c.target.wall)));
    else
      rows.emplace_back(
          "plate",
          html_escape(fmt::format(
              "{} x {} x {} mm{}{}", mm_on_page(plate[0]), mm_on_page(plate[1]),
              mm_on_page(plate[2]),
              c.laminate.present() ? "" : fmt::format(" of {}", c.target.material),
              c.target.fixed_edge_width > 0.0
                  ? fmt::format(", edges held over {} mm", mm_on_page(c.target.fixed_edge_width))
                  : ", edges free")));
    rows.emplace_back(
        "projectile",
        html_escape(fmt::format(
            "{} mm {} {} at {:g} m/s{}", mm_on_page(c.projectile.diameter), c.projectile.material,
            c.projectile.shape, c.projectile.velocity,
            c.projectile.obliquity == 0.0
                ? std::string()
                : fmt::format(", {:g} degrees from the normal in the {} plane",
                              c.projectile.obliquity, to_string(c.projectile.obliquity_plane)))));
    const std::string symmetry =
        c.model.symmetry == Symmetry::quarter ? "quarter model (mirror planes x = 0 and y = 0)"
        : c.model.symmetry == Symmetry::half
            ? fmt::format("half model (mirror plane {} = 0)", to_string(c.model.mirror_plane))
            : "full model";
    rows.emplace_back("resolution",
                      html_escape(fmt::format(
                          "spacing {} mm, h = {:g} dp ({} kernel), {} particles, {}",
                          mm_on_page(c.model.spacing), c.model.smoothing_ratio,
                          to_string(c.model.kernel), num(r.summary["particles"], 9), symmetry)));
    std::string model;
    if (c.laminate.present()) {
      model = c.laminate.damage
                  ? "Chang-Chang damage (Yashiro et al. Eqs. 3-6) with the degradation of Table 4"
                  : "no damage";
      if (c.laminate.damage) {
        model += c.laminate.nonlinear_shear ? ", nonlinear shear (Eq. 7)" : ", linear shear";
        model +=
            fmt::format(", failure judged on the {} stress",
                        c.laminate.failure_stress == FailureStress::particle ? "particle's own"
                                                                             : "kernel-averaged");
        model += c.laminate.delamination_opens ? ", delamination opens" : "";
        model += c.laminate.matrix_cracks_open ? ", matrix cracks open" : "";
        model += fmt::format(", delamination strengths of the {}",
                             to_string(c.laminate.delamination_strengths));
      }
    } else {
      model = "isotropic target, no damage model";
    }
    model += fmt::format("; artificial viscosity alpha {:g}, beta {:g}; artificial stress {}",
                         c.sph.viscosity_alpha, c.sph.viscosity_beta,
                         c.sph.artificial_stress ? "on" : "off");
    rows.emplace_back("model", html_escape(model));
    rows.emplace_back("run",
                      html_escape(fmt::format(
                          "to {:g} us (CFL {:g}), {} steps, {} threads, {}", c.run.end_time * 1e6,
                          c.run.cfl, num(r.summary["steps"], 9), num(r.summary["threads"], 4),
                          r.summary.value("version", std::string("version unknown")))));
  }
  std::string out = "<dl class=\"case\">\n";
  for (const auto& [term, text] : rows)
    out += fmt::format("<dt>{}</dt><dd>{}</dd>\n", html_escape(term), text);
  return out + "</dl>\n";
}

// --- the headline numbers -----------------------------------------------------

std::string card(std::string_view value, std::string_view label) {
  return fmt::format(
      "<div class=\"card\"><div class=\"value\">{}</div><div class=\"label\">{}</div></div>\n",
      html_escape(value), html_escape(label));
}

std::string headline(const json& s) {
  std::string out = "<div class=\"cards\">\n";
  out += card(num(json_at(s, {"projectile", "residual_velocity"}), 4, "m/s"), "residual velocity");
  out += card(yes_no(json_at(s, {"projectile", "perforated"})), "perforated");
  out +=
      card(num(json_at(s, {"projectile", "penetration_depth_mm"}), 3, "mm"), "penetration depth");
  out += card(num(json(total_delaminated_area(s)), 4, "mm2"), "delaminated area, all interfaces");
  out += card(percent(s["energy_balance_error"]), "energy balance error");
  out += card(duration(s["wall_seconds"]), "wall time");
  return out + "</div>\n";
}

std::string results(const json& s) {
  std::string out = headline(s);

  const json& interfaces = json_at(s, {"damage", "interfaces"});
  if (interfaces.is_array() && !interfaces.empty()) {
    out += "<h3>Delamination per interface</h3>\n";
    std::vector<std::vector<std::string>> rows;
    for (const auto& i : interfaces) {
      const json& onset = i.contains("onset_after_contact_s") ? i["onset_after_contact_s"] : json();
      rows.push_back({html_escape(i.value("name", "?")), fixed(json_at(i, {"z_mm"}), 3),
                      num(json_at(i, {"area_mm2"}), 4), num(json_at(i, {"extent_x_mm"}), 3),
                      num(json_at(i, {"extent_y_mm"}), 3), num(json_at(i, {"patches"}), 6),
                      onset.is_number() ? fmt::format("{:.3g}", onset.get<double>() * 1e6) : "-"});
    }
    out += "<div class=\"scroll\">" +
           html_table({"interface", "z (mm)", "area (mm2)", "extent x (mm)", "extent y (mm)",
                       "patches", "onset after contact (us)"},
                      rows) +
           "</div>\n";
  }

  out += "<div class=\"tables\">\n<section>\n<h3>Damage per mode</h3>\n";
  {
    std::vector<std::string> header{"mode", "particles, whole plate"};
    const json& per_ply = json_at(s, {"damage", "counts_per_ply"});
    std::vector<std::vector<std::string>> rows;
    for (int mode : damage_severity_order) {
      const std::string name(damage_mode_name(mode));
      rows.push_back({swatch(damage_mode_colour(mode)) + html_escape(damage_mode_label(mode)),
                      num(json_at(s, {"damage", "counts", name.c_str()}), 9)});
    }
    out += html_table(header, rows);
    if (per_ply.is_array() && !per_ply.empty()) {
      std::vector<std::string> h{"ply", "angle (deg)"};
      for (int mode : damage_severity_order) h.push_back(html_escape(damage_mode_label(mode)));
      std::vector<std::vector<std::string>> ply_rows;
      for (const auto& p : per_ply) {
        std::vector<std::string> row{num(json_at(p, {"ply"}), 6), num(json_at(p, {"angle"}), 4)};
        for (int mode : damage_severity_order) {
          const std::string name(damage_mode_name(mode));
          row.push_back(num(json_at(p, {name.c_str()}), 9));
        }
        ply_rows.push_back(std::move(row));
      }
      out +=
          "<details><summary>per ply (top ply first, interlayers excluded)</summary>\n"
          "<div class=\"scroll\">" +
          html_table(h, ply_rows) + "</div></details>\n";
    }
  }

  out += "</section>\n<section>\n<h3>Faces and crater</h3>\n";
  {
    std::vector<std::vector<std::string>> rows;
    for (const auto& [key, name] :
         {std::pair{"front_face", "front face"}, {"back_face", "back face"}}) {
      rows.push_back({name, num(json_at(s, {"damage", key, "matrix_extent_x_mm"}), 3),
                      num(json_at(s, {"damage", key, "matrix_extent_y_mm"}), 3),
                      num(json_at(s, {"damage", key, "fiber_broken"}), 9),
                      num(json_at(s, {"damage", key, "matrix_cracks"}), 6)});
    }
    out += html_table({"face", "matrix damage extent x (mm)", "extent y (mm)",
                       "particles with broken fibres", "matrix cracks"},
                      rows);
    out += html_table({"crater", "depth (mm)", "width x (mm)", "width y (mm)"},
                      {{"front face", num(json_at(s, {"damage", "crater", "depth_mm"}), 3),
                        num(json_at(s, {"damage", "crater", "width_mm"}), 3),
                        num(json_at(s, {"damage", "crater", "width_y_mm"}), 3)}});
  }

  out += "</section>\n<section>\n<h3>Energy balance</h3>\n";
  out += html_table(
      {"energy, whole system", "J"},
      {{"initial", num(json_at(s, {"energy", "initial_J"}), 6)},
       {"final", num(json_at(s, {"energy", "final_J"}), 6)},
       {"kinetic", num(json_at(s, {"energy", "kinetic_J"}), 6)},
       {"internal", num(json_at(s, {"energy", "internal_J"}), 6)},
       {"contact", num(json_at(s, {"energy", "contact_J"}), 6)},
       {"released by damage (in internal)", num(json_at(s, {"energy", "damage_released_J"}), 6)},
       {"balance error at the end", percent(s["energy_balance_error"])},
       {"largest balance error", percent(s["energy_balance_error_max"])},
       {"momentum drift", num(s["momentum_drift"], 3)}});

  out += "</section>\n<section>\n<h3>The run</h3>\n";
  out +=
      html_table({"", ""}, {{"status", html_escape(s.value("status", "?"))},
                            {"time reached", num(json(s.value("time", NAN) * 1e6), 4, "us")},
                            {"steps", num(s["steps"], 9)},
                            {"particles (modelled)", num(s["particles"], 9)},
                            {"wall time", duration(s["wall_seconds"])},
                            {"threads", num(s["threads"], 4)},
                            {"particle steps per second", num(s["particle_steps_per_second"], 3)},
                            {"resumed", num(s["resumes"], 4, "times")}});
  return out + "</section>\n</div>\n";
}

// --- the maps -----------------------------------------------------------------

// A human name for a map view (analysis/damage_maps names them).
std::string view_title(const std::string& view) {
  static const std::map<std::string, std::string> titles{
      {"front", "front face (impact side)"},
      {"back", "back face"},
      {"n_section", "N-section (x = 0)"},
      {"p_section", "P-section (y = 0)"},
      {"projected", "damage projected through the thickness"},
      {"shear_n_section", "shear share, N-section"},
      {"shear_p_section", "shear share, P-section"}};
  if (const auto t = titles.find(view); t != titles.end()) return t->second;
  if (view.starts_with("delamination_"))
    return fmt::format("delamination, interface {}", view.substr(13));
  return view;
}

// Sorted as their numbers, not as text ("10.00" after "4.00").
std::vector<std::string> sorted_times(const std::set<std::string>& times) {
  std::vector<std::string> out(times.begin(), times.end());
  std::sort(out.begin(), out.end(),
            [](const std::string& a, const std::string& b) { return std::stod(a) < std::stod(b); });
  return out;
}

std::string select(std::string_view key, std::string_view label,
                   const std::vector<std::pair<std::string, std::string>>& options,
                   std::size_t chosen) {
  std::string out = fmt::format(
      "<label>{} <button type=\"button\" data-step=\"-1\" data-for=\"{}\" aria-label=\"earlier\">"
      "&#9664;</button> <select data-key=\"{}\">",
      html_escape(label), key, key);
  for (std::size_t k = 0; k < options.size(); ++k)
    out += fmt::format("<option value=\"{}\"{}>{}</option>", html_escape(options[k].first),
                       k == chosen ? " selected" : "", html_escape(options[k].second));
  out += fmt::format(
      "</select> <button type=\"button\" data-step=\"1\" data-for=\"{}\" aria-label=\"later\">"
      "&#9654;</button></label>\n",
      key);
  return out;
}

std::vector<std::pair<std::string, std::string>> time_options(
    const std::vector<std::string>& times) {
  std::vector<std::pair<std::string, std::string>> out;
  out.reserve(times.size());
  for (const auto& t : times) out.emplace_back(t, t + " us after contact");
  return out;
}

// Figure ids, map0, map1, ...: the self-check (#selftest) records them.
std::string figure_id(std::size_t& counter) { return fmt::format("map{}", counter++); }

// One run's maps: every view at the time chosen (the first: the paper's 0.4 us).
std::string run_maps(const RunFolder& r) {
  if (r.maps.empty()) return "<p>No damage maps were written.</p>\n";
  std::set<std::string> time_set;
  std::vector<std::string> views;
  for (const auto& m : r.maps) {
    time_set.insert(m.time);
    if (std::find(views.begin(), views.end(), m.view) == views.end()) views.push_back(m.view);
  }
  const auto times = sorted_times(time_set);
  std::string out = "<div class=\"maps\">\n<div class=\"controls\">\n";
  out += select("time", "time", time_options(times), 0);
  out += "</div>\n<div class=\"grid\">\n";
  std::size_t counter = 0;
  for (const auto& view : views)
    for (const auto& t : times) {
      const auto m = std::find_if(r.maps.begin(), r.maps.end(),
                                  [&](const MapImage& i) { return i.view == view && i.time == t; });
      out +=
          fmt::format("<figure id=\"{}\" data-time=\"{}\" data-view=\"{}\"{}>", figure_id(counter),
                      html_escape(t), html_escape(view), t == times.front() ? "" : " hidden");
      out += m == r.maps.end() ? "<div class=\"missing\">no map at this time</div>"
                               : image(m->file, view_title(view) + ", " + t + " us");
      out += fmt::format("<figcaption>{}, {} us after contact</figcaption></figure>\n",
                         html_escape(view_title(view)), html_escape(t));
    }
  return out + "</div>\n</div>\n";
}

// Several runs' maps: one view at one time, the runs side by side.
std::string compared_maps(const std::vector<RunFolder>& runs) {
  std::set<std::string> time_set;
  std::vector<std::string> views;
  for (const auto& r : runs)
    for (const auto& m : r.maps) {
      time_set.insert(m.time);
      if (std::find(views.begin(), views.end(), m.view) == views.end()) views.push_back(m.view);
    }
  if (views.empty()) return "<p>No damage maps were written.</p>\n";
  const auto times = sorted_times(time_set);
  std::vector<std::pair<std::string, std::string>> view_options;
  view_options.reserve(views.size());
  for (const auto& v : views) view_options.emplace_back(v, view_title(v));
  std::string out = "<div class=\"maps\">\n<div class=\"controls\">\n";
  out += select("view", "view", view_options, 0);
  out += select("time", "time", time_options(times), 0);
  out += "</div>\n<div class=\"grid\">\n";
  std::size_t counter = 0;
  for (const auto& view : views)
    for (const auto& t : times)
      for (const auto& r : runs) {
        const auto m = std::find_if(r.maps.begin(), r.maps.end(), [&](const MapImage& i) {
          return i.view == view && i.time == t;
        });
        const bool shown = view == views.front() && t == times.front();
        out += fmt::format("<figure id=\"{}\" data-time=\"{}\" data-view=\"{}\"{}>",
                           figure_id(counter), html_escape(t), html_escape(view),
                           shown ? "" : " hidden");
        out += m == r.maps.end() ? "<div class=\"missing\">no map at this time</div>"
                                 : image(m->file, label_of(r) + ", " + view_title(view));
        out += fmt::format("<figcaption>{}</figcaption></figure>\n", html_escape(label_of(r)));
      }
  return out + "</div>\n</div>\n";
}

std::string warnings(const std::vector<std::string>& list) {
  if (list.empty()) return "<p>None.</p>\n";
  std::string out = "<ul class=\"warnings\">\n";
  for (const auto& w : list) out += "<li>" + html_escape(w) + "</li>\n";
  return out + "</ul>\n";
}

std::string status_badge(const json& s) {
  const std::string status = s.value("status", "unknown");
  return fmt::format("<span class=\"status {}\">{}</span>", html_escape(status),
                     html_escape(status));
}

std::string page(std::string_view title, std::string_view body) {
  return html_page(title, resources::report_css, resources::report_js, body);
}

std::string footer(std::string_view version) {
  return fmt::format(
      "<footer>Written by {} from the files of the run (summary.json, case.resolved.toml, "
      "maps/, history.png); docs/outputs.md explains every number.</footer>\n",
      html_escape(version));
}

// --- several runs in one table ------------------------------------------------

std::string comparison_table(const std::vector<RunFolder>& runs) {
  std::vector<std::string> header{"run"};
  for (const auto& r : runs) header.push_back(html_escape(label_of(r)));
  struct Row {
    std::string name;
    std::string (*value)(const RunFolder&);
  };
  const std::vector<Row> rows_of{
      {"status", [](const RunFolder& r) { return html_escape(r.summary.value("status", "?")); }},
      {"impact velocity (m/s)", [](const RunFolder& r) { return num(json(velocity_of(r)), 4); }},
      {"spacing (mm)",
       [](const RunFolder& r) {
         return r.c ? fmt::format("{:g}", r.c->model.spacing * 1e3) : std::string("n/a");
       }},
      {"lay-up",
       [](const RunFolder& r) {
         return r.c && r.c->laminate.present() ? html_escape(r.c->laminate.layup)
                                               : std::string("-");
       }},
      {"residual velocity (m/s)",
       [](const RunFolder& r) {
         return num(json_at(r.summary, {"projectile", "residual_velocity"}));
       }},
      {"perforated",
       [](const RunFolder& r) {
         return yes_no(json_at(r.summary, {"projectile", "perforated"}));
       }},
      {"penetration depth (mm)",
       [](const RunFolder& r) {
         return num(json_at(r.summary, {"projectile", "penetration_depth_mm"}), 3);
       }},
      {"delaminated area (mm2)",
       [](const RunFolder& r) { return num(json(total_delaminated_area(r.summary))); }},
      {"energy balance error",
       [](const RunFolder& r) { return percent(r.summary["energy_balance_error"]); }},
      {"wall time", [](const RunFolder& r) { return duration(r.summary["wall_seconds"]); }},
  };
  std::vector<std::vector<std::string>> rows;
  for (const auto& row : rows_of) {
    std::vector<std::string> cells{html_escape(row.name)};
    for (const auto& r : runs) cells.push_back(row.value(r));
    rows.push_back(std::move(cells));
  }
  // Per interface and per mode, as many rows as the runs have.
  std::size_t interfaces = 0;
  for (const auto& r : runs) {
    const json& list = json_at(r.summary, {"damage", "interfaces"});
    if (list.is_array()) interfaces = std::max(interfaces, list.size());
  }
  for (std::size_t k = 0; k < interfaces; ++k) {
    std::vector<std::string> cells{fmt::format("delaminated area, interface {} (mm2)", k)};
    for (const auto& r : runs) {
      const json& list = json_at(r.summary, {"damage", "interfaces"});
      cells.push_back(list.is_array() && k < list.size()
                          ? html_escape(list[k].value("name", "")) + ": " +
                                num(json_at(list[k], {"area_mm2"}))
                          : "-");
    }
    rows.push_back(std::move(cells));
  }
  for (int mode : damage_severity_order) {
    const std::string name(damage_mode_name(mode));
    std::vector<std::string> cells{swatch(damage_mode_colour(mode)) +
                                   html_escape(damage_mode_label(mode) + " (particles)")};
    for (const auto& r : runs)
      cells.push_back(num(json_at(r.summary, {"damage", "counts", name.c_str()}), 9));
    rows.push_back(std::move(cells));
  }
  std::vector<std::string> warn_cells{"warnings"};
  for (const auto& r : runs) warn_cells.push_back(fmt::format("{}", r.warnings.size()));
  rows.push_back(std::move(warn_cells));
  return "<div class=\"scroll\">" + html_table(header, rows) + "</div>\n";
}

std::string all_warnings(const std::vector<RunFolder>& runs) {
  std::vector<std::string> list;
  for (const auto& r : runs)
    for (const auto& w : r.warnings) list.push_back(label_of(r) + ": " + w);
  return warnings(list);
}

std::string members_body(const std::vector<RunFolder>& runs, const fs::path& page_folder) {
  std::string out = "<h2 id=\"runs\">The runs side by side</h2>\n" + comparison_table(runs);
  out += "<p>Each run's own page: ";
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const fs::path page_file = runs[k].dir / "report.html";
    out += fmt::format("{}<a href=\"{}\">{}</a>", k ? ", " : "",
                       html_escape(fs::relative(page_file, page_folder).generic_string()),
                       html_escape(label_of(runs[k])));
  }
  out += " (beside this page when its folder travels with it).</p>\n";
  out += "<h2 id=\"maps\">Damage maps</h2>\n" + compared_maps(runs);
  out += "<h2 id=\"warnings\">Warnings</h2>\n" + all_warnings(runs);
  return out;
}

std::string nav(std::initializer_list<std::pair<const char*, const char*>> links) {
  std::string out = "<nav>";
  for (const auto& [id, name] : links) out += fmt::format("<a href=\"#{}\">{}</a>", id, name);
  return out + "</nav>\n";
}

// The sweep table as it is, the numbers as they stand in sweep.csv.
std::string sweep_table(const fs::path& csv_file) {
  std::ifstream in(csv_file);
  if (!in) throw IoError(fmt::format("{}: cannot be read", csv_file.string()));
  std::string line;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cells;
    for (const auto piece : split(line, ',')) cells.push_back(html_escape(piece));
    if (header.empty())
      header = std::move(cells);
    else
      rows.push_back(std::move(cells));
  }
  return "<div class=\"scroll\">" + html_table(header, rows, "class=\"sweep\"") + "</div>\n";
}

std::string findings_table(const json& v) {
  std::vector<std::vector<std::string>> rows;
  if (v.contains("findings") && v["findings"].is_array())
    for (const auto& f : v["findings"]) {
      const bool pass = f.value("pass", false);
      rows.push_back({num(json_at(f, {"number"}), 3), html_escape(f.value("name", "")),
                      pass ? "PASS" : "FAIL", html_escape(f.value("text", ""))});
    }
  // The verdict cells and the measured text are styled by class.
  std::string table =
      html_table({"#", "finding", "verdict", "measured"}, rows, "class=\"findings\"");
  std::string out;
  std::size_t from = 0;
  // Mark each verdict cell with its class (html_table writes plain cells).
  while (true) {
    const auto pass = table.find("<td>PASS</td>", from), fail = table.find("<td>FAIL</td>", from);
    const auto next = std::min(pass, fail);
    if (next == std::string::npos) break;
    out += table.substr(from, next - from);
    out += next == pass ? "<td class=\"pass\">PASS</td>" : "<td class=\"fail\">FAIL</td>";
    from = next + 13;
  }
  out += table.substr(from);
  return "<div class=\"scroll\">" + out + "</div>\n";
}

// The case a study ran, from a member's name "<case>-v<velocity>" (study.cpp,
// ballistic.cpp name members so), less that suffix.
std::string study_case_name(const RunFolder& member) {
  std::string name = member.summary.value("case", std::string("?"));
  const std::string suffix = "-" + member.dir.filename().string();
  if (name.size() > suffix.size() && name.ends_with(suffix))
    name.resize(name.size() - suffix.size());
  return name;
}

std::vector<RunFolder> study_members(const fs::path& study, const char* table = "sweep.csv") {
  // The members in the order of the table's rows (the velocities as given).
  std::vector<RunFolder> runs;
  std::ifstream in(study / table);
  std::string line;
  bool header = true;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (header) {
      header = false;
      continue;
    }
    const std::string velocity(split(line, ',').front());
    const fs::path dir = study / ("v" + velocity);
    if (fs::exists(dir / "summary.json")) runs.push_back(read_run(dir));
  }
  return runs;
}

}  // namespace

void write_run_report(const fs::path& run) {
  const RunFolder r = read_run(run);
  const json& s = r.summary;
  const std::string title = fmt::format("{}: {:g} m/s", s.value("case", "run"), velocity_of(r));
  std::string body = fmt::format("<header><h1>{} {}</h1>\n", html_escape(title), status_badge(s));
  body += fmt::format("<p>lamina report of the run in {}</p>\n",
                      html_escape(fs::absolute(run).lexically_normal().string()));
  body += nav({{"case", "case"},
               {"results", "results"},
               {"maps", "damage maps"},
               {"history", "history"},
               {"warnings", "warnings"}});
  body += "</header>\n<main>\n";
  body += "<h2 id=\"case\">The case</h2>\n" + case_in_words(r);
  body += "<h2 id=\"results\">Results</h2>\n" + results(s);
  body += "<h2 id=\"maps\">Damage maps</h2>\n";
  body +=
      "<p>The whole plate (the modelled part mirrored), each particle in the colour of its most "
      "severe damage mode; times after first contact. <code>view.py</code> shows the same in "
      "ParaView.</p>\n";
  body += run_maps(r);
  body += "<h2 id=\"history\">History</h2>\n<div class=\"plots\">";
  const std::string plot = json_at(s, {"outputs", "history_plot"}).is_string()
                               ? json_at(s, {"outputs", "history_plot"}).get<std::string>()
                               : "history.png";
  body += fs::exists(run / plot) ? image(run / plot, "history of the run")
                                 : "<p>No history plot was written.</p>";
  body += "</div>\n<h2 id=\"warnings\">Warnings</h2>\n" + warnings(r.warnings);
  body += "</main>\n" + footer(s.value("version", "lamina"));
  write_file_atomically(run / "report.html", page(title, body));
}

void write_study_report(const fs::path& study) {
  const fs::path csv = study / "sweep.csv";
  if (!fs::exists(csv)) throw IoError(fmt::format("{}: no sweep.csv", study.string()));
  const std::vector<RunFolder> runs = study_members(study);
  std::optional<json> validation;
  if (fs::exists(study / "validation.json")) validation = read_json_file(study / "validation.json");
  std::string title = validation ? fmt::format("validation, {} resolution",
                                               validation->value("resolution", std::string("?")))
                                 : "sweep";
  if (!runs.empty() && !validation) title += ": " + study_case_name(runs.front());
  std::string body = fmt::format("<header><h1>{}", html_escape(title));
  if (validation) {
    const bool all = validation->value("all_pass", false);
    body += fmt::format(" <span class=\"status {0}\">{1}</span>", all ? "pass" : "fail",
                        all ? "all findings pass" : "not all findings pass");
  }
  body += fmt::format("</h1>\n<p>lamina report of the study in {}</p>\n",
                      html_escape(fs::absolute(study).lexically_normal().string()));
  body += nav({{"findings", validation ? "findings" : "table"},
               {"plots", "plots"},
               {"runs", "runs"},
               {"maps", "damage maps"},
               {"warnings", "warnings"}});
  body += "</header>\n<main>\n";
  if (validation) {
    body += "<h2 id=\"findings\">The paper's findings</h2>\n";
    body +=
        "<p>Each judged as docs/validation.md, \"How each finding is judged\", states it "
        "(validation.json).</p>\n";
    body += findings_table(*validation);
    body += "<h2>The series</h2>\n";
  } else {
    body += "<h2 id=\"findings\">The table</h2>\n";
  }
  body += "<p>sweep.csv, one row per impact velocity (docs/outputs.md).</p>\n" + sweep_table(csv);
  body += "<h2 id=\"plots\">Plots</h2>\n<div class=\"plots\">\n";
  for (const char* plot : {"delamination_area.png", "residual_velocity.png"})
    body += "<p>" + image(study / plot, plot) + "</p>\n";
  body += "</div>\n";
  body += members_body(runs, study);
  body += "</main>\n" +
          footer(runs.empty() ? "lamina" : runs.front().summary.value("version", "lamina"));
  write_file_atomically(study / "report.html", page(title, body));
}

void write_ballistic_report(const fs::path& study) {
  const fs::path csv = study / "ballistic.csv";
  if (!fs::exists(csv) || !fs::exists(study / "ballistic.json"))
    throw IoError(fmt::format("{}: no ballistic.csv and ballistic.json", study.string()));
  const json b = read_json_file(study / "ballistic.json");
  const std::vector<RunFolder> runs = study_members(study, "ballistic.csv");
  std::string title = "ballistic limit";
  if (!runs.empty()) title += ": " + study_case_name(runs.front());
  std::string body = fmt::format("<header><h1>{}</h1>\n", html_escape(title));
  body += fmt::format("<p>lamina report of the ballistic study in {}</p>\n",
                      html_escape(fs::absolute(study).lexically_normal().string()));
  body += nav({{"limit", "limit"},
               {"table", "members"},
               {"plots", "plot"},
               {"runs", "runs"},
               {"maps", "damage maps"},
               {"warnings", "warnings"}});
  body += "</header>\n<main>\n<h2 id=\"limit\">The ballistic limit</h2>\n<div class=\"cards\">";
  body += card(fmt::format("{} ± {} m/s", num(json_at(b, {"ballistic_limit_m_s"}), 4),
                           num(json_at(b, {"ballistic_limit_uncertainty_m_s"}), 2)),
               "ballistic limit (bisection)");
  const json& f = json_at(b, {"fit"});
  const bool fitted = f.is_object() && f.contains("a");
  if (fitted) {
    body += card(fmt::format("{} ± {}", num(json_at(f, {"a"}), 4), num(json_at(f, {"a_error"}), 2)),
                 "a");
    body += card(fmt::format("{} ± {}", num(json_at(f, {"p"}), 4), num(json_at(f, {"p_error"}), 2)),
                 "p");
    body += card(fmt::format("{} ± {} m/s", num(json_at(f, {"v_bl_m_s"}), 4),
                             num(json_at(f, {"v_bl_error_m_s"}), 2)),
                 "v_bl of the fit");
    body += card(fmt::format("{} m/s", num(json_at(f, {"rms_residual_m_s"}), 3)),
                 "rms residual of the fit");
  }
  body += "</div>\n";
  body += fitted ? "<p>The fit: v_r = a (v^p - v_bl^p)^(1/p) (Lambert and Jonas 1976) through the "
                   "perforating members, v_bl held in the bisection's bracket; errors are one "
                   "standard error (ballistic.json, docs/outputs.md).</p>\n"
                 : fmt::format("<p>No fit: {}.</p>\n",
                               html_escape(json_at(f, {"note"}).is_string()
                                               ? json_at(f, {"note"}).get<std::string>()
                                               : std::string("not enough members")));
  body += "<h2 id=\"table\">The members</h2>\n";
  body += "<p>ballistic.csv, one row per member by impact velocity (docs/outputs.md).</p>\n" +
          sweep_table(csv);
  body += "<h2 id=\"plots\">Plot</h2>\n<div class=\"plots\">\n<p>" +
          image(study / "residual_velocity.png", "residual velocity against impact velocity") +
          "</p>\n</div>\n";
  body += members_body(runs, study);
  body += "</main>\n" +
          footer(runs.empty() ? "lamina" : runs.front().summary.value("version", "lamina"));
  write_file_atomically(study / "report.html", page(title, body));
}

void write_comparison_report(const std::vector<fs::path>& runs, const fs::path& file) {
  std::vector<RunFolder> folders;
  folders.reserve(runs.size());
  for (const auto& dir : runs) folders.push_back(read_run(dir));
  const std::string title = fmt::format("{} runs compared", folders.size());
  std::string body = fmt::format("<header><h1>{}</h1>\n", html_escape(title));
  body += nav({{"runs", "runs"}, {"maps", "damage maps"}, {"warnings", "warnings"}});
  body += "</header>\n<main>\n";
  const fs::path folder = fs::absolute(file).parent_path();
  body += members_body(folders, folder);
  body += "</main>\n" +
          footer(folders.empty() ? "lamina" : folders.front().summary.value("version", "lamina"));
  write_file_atomically(file, page(title, body));
}

fs::path write_report(const std::vector<fs::path>& folders, const fs::path& out) {
  if (folders.empty()) throw InputError("report: name at least one folder");
  for (const auto& f : folders)
    if (!fs::exists(f / "summary.json") && !fs::exists(f / "sweep.csv") &&
        !fs::exists(f / "ballistic.json"))
      throw InputError(fmt::format(
          "{}: neither a run's folder (summary.json) nor a study's (sweep.csv, ballistic.json)",
          f.string()));
  if (folders.size() == 1) {
    const fs::path& f = folders.front();
    if (fs::exists(f / "ballistic.json")) {
      write_ballistic_report(f);
    } else if (fs::exists(f / "sweep.csv")) {
      write_study_report(f);
    } else {
      write_run_report(f);
      // The ParaView script too, for runs from before it existed.
      if (fs::exists(f / "particles.pvd") && fs::exists(f / "case.resolved.toml")) {
        try {
          write_view_script(read_case(f / "case.resolved.toml"), f);
        } catch (const InputError&) {
          // The report says that the case does not read.
        }
      }
    }
    const fs::path page_file = f / "report.html";
    if (!out.empty() && fs::absolute(out) != fs::absolute(page_file))
      write_file_atomically(out, read_file(page_file));
    return out.empty() ? page_file : out;
  }
  for (const auto& f : folders)
    if (!fs::exists(f / "summary.json"))
      throw InputError(fmt::format(
          "{}: a study's folder can't be compared with others; name its members (v<velocity>/)",
          f.string()));
  fs::path file = out.empty() ? fs::path("comparison.html") : out;
  write_comparison_report(folders, file);
  return file;
}

}  // namespace lamina
