#include "lamina/run/ballistic.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>

#include "lamina/analysis/lambert_jonas.hpp"
#include "lamina/core/clock.hpp"
#include "lamina/core/error.hpp"
#include "lamina/io/atomic_file.hpp"
#include "lamina/io/json_path.hpp"
#include "lamina/io/xy_plot.hpp"
#include "lamina/run/report.hpp"
#include "lamina/run/study_members.hpp"
#include "lamina/setup/case_reader.hpp"
#include "lamina/setup/units.hpp"

namespace lamina {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using ojson = nlohmann::ordered_json;

// Bisection's velocities are rounded to this (m/s), so that folder names and
// case files say them exactly; the tolerance may not be finer.
constexpr double velocity_step = 0.01;
constexpr double finest_tolerance = 0.1;

// Above the bracket the curve's members reach at least this multiple of its
// upper end, beyond the given range if need be: points that all sit just
// above the limit pin the curve's shape (p) no better than one point does.
constexpr double curve_reach = 1.5;

double rounded(double v) { return std::round(v / velocity_step) * velocity_step; }

// What the study keeps of one member.
struct Member {
  double velocity = 0.0;  // m/s
  std::string role;       // "bracket", "bisection", "curve"
  std::string status = "missing";
  std::string outcome = "undecided";
  double residual = NAN;  // m/s, along -z at the outcome
  double outcome_time = NAN, wall = NAN;
  bool perforated() const { return outcome == "perforated"; }
};

class Study {
 public:
  Study(const fs::path& case_file, const BallisticOptions& o) : case_file_(case_file), o_(o) {}

  // Runs (or finds done) the member at v; false when it did not complete.
  bool member(double v, const std::string& role) {
    if (auto it = members_.find(v); it != members_.end()) return it->second.status == "completed";
    std::vector<std::string> sets = o_.sets;
    sets.push_back(fmt::format("projectile.velocity={}", v));
    Case c = read_case(case_file_, sets);
    c.run.name = fmt::format("{}-{}", c.run.name, velocity_folder(v));
    c.run.stop_at_outcome = true;
    c.run.end_time = o_.max_time > 0.0 ? o_.max_time : automatic_max_time(c, v);
    const fs::path dir = o_.out / velocity_folder(v);
    ++index_;
    if (member_done(dir, c)) {
      if (!o_.run.quiet)
        std::fprintf(stderr, "ballistic: %g m/s already done in %s\n", v, dir.c_str());
    } else {
      if (!o_.run.quiet)
        std::fprintf(stderr, "ballistic: running %g m/s (%s) into %s\n", v, role.c_str(),
                     dir.c_str());
      RunOptions run = o_.run;
      run.out = dir;
      const StudyProgress progress{
          .label = fmt::format("ballistic member {} of about {}, {:g} m/s", index_,
                               index_ + members_after_, v),
          .members_after = members_after_,
          .seconds_per_member = runs_ > 0 ? seconds_ / static_cast<double>(runs_) : 0.0};
      run.study = &progress;
      const auto start = std::chrono::steady_clock::now();
      const RunResult r = run_simulation(c, run);
      seconds_ += seconds_since(start);
      ++runs_;
      if (r.status == RunStatus::interrupted) interrupted_ = true;
    }
    Member m;
    m.velocity = v;
    m.role = role;
    if (const auto s = read_json(dir / "summary.json")) {
      m.status = s->value("status", "missing");
      const json projectile = s->value("projectile", json::object());
      if (projectile.value("outcome", json()).is_string())
        m.outcome = projectile["outcome"].get<std::string>();
      // The speed along its flight: the whole projectile's velocity vector
      // (its -z component, residual_velocity, at normal incidence).
      m.residual = json_number(*s, {"projectile", "residual_velocity"});
      if (const json vec = projectile.value("residual_velocity_vector_m_s", json());
          vec.is_array() && vec.size() == 3 && vec[0].is_number() && vec[1].is_number() &&
          vec[2].is_number()) {
        double sum = 0.0;
        for (const auto& x : vec) sum += x.get<double>() * x.get<double>();
        m.residual = std::sqrt(sum);
      }
      m.outcome_time = json_number(*s, {"projectile", "outcome_time_s"});
      m.wall = json_number(*s, {"wall_seconds"});
    }
    members_[v] = m;
    if (m.status != "completed") {
      std::fprintf(stderr, "ballistic: the member at %g m/s did not complete (%s); see %s\n", v,
                   m.status.c_str(), (dir / "summary.json").c_str());
      return false;
    }
    if (m.outcome == "undecided") {
      std::fprintf(stderr,
                   "ballistic: at %g m/s the outcome was not decided by %s, the latest the "
                   "member may run to; give a later --max-time\n",
                   v, format_quantity(c.run.end_time, Dimension::time).c_str());
      return false;
    }
    return true;
  }

  bool perforated(double v) const { return members_.at(v).perforated(); }
  bool interrupted() const { return interrupted_; }
  void expect_after(std::size_t n) { members_after_ = n; }
  const std::map<double, Member>& members() const { return members_; }

 private:
  const fs::path case_file_;
  const BallisticOptions& o_;
  std::map<double, Member> members_;
  std::size_t index_ = 0, members_after_ = 0, runs_ = 0;
  double seconds_ = 0.0;
  bool interrupted_ = false;
};

// Bisection steps from a bracket of width w down to the tolerance.
std::size_t bisections(double w, double tolerance) {
  return w > tolerance ? static_cast<std::size_t>(std::ceil(std::log2(w / tolerance))) : 0;
}

// The table, ballistic.json and the plot; `bracketed` false when the range
// did not bracket the limit (then lo, hi are not used and the limit is null).
void write_results(const BallisticOptions& o, const Study& study, bool bracketed, double lo,
                   double hi, const std::optional<LambertJonasFit>& fit,
                   const std::string& fit_note) {
  // ballistic.csv, one row per member by velocity.
  std::string csv =
      "velocity_m_s,role,status,outcome,perforated,residual_velocity_m_s,outcome_time_s,"
      "wall_seconds,folder\n";
  XySeries points{"members (not perforated at 0)", {}, {}}, curve{"Lambert-Jonas fit", {}, {}};
  ojson members = ojson::array();
  double v_max = 0.0;
  for (const auto& [v, m] : study.members()) {
    const double vr = m.perforated() ? m.residual : 0.0;
    csv += fmt::format("{:g},{},{},{},{},{:.6g},{:.6g},{:.6g},{}\n", v, m.role, m.status, m.outcome,
                       m.perforated() ? 1 : 0, vr, m.outcome_time, m.wall, velocity_folder(v));
    points.x.push_back(v);
    points.y.push_back(vr);
    v_max = std::max(v_max, v);
    members.push_back({{"velocity_m_s", v},
                       {"role", m.role},
                       {"status", m.status},
                       {"outcome", m.outcome},
                       {"perforated", m.perforated()},
                       {"residual_velocity_m_s", number_or_null(vr)},
                       {"outcome_time_s", number_or_null(m.outcome_time)},
                       {"folder", velocity_folder(v)}});
  }
  points.points_only = true;
  write_file_atomically(o.out / "ballistic.csv", csv);

  ojson j;
  j["ballistic_limit_m_s"] = bracketed ? ojson(0.5 * (lo + hi)) : ojson(nullptr);
  j["ballistic_limit_uncertainty_m_s"] = bracketed ? ojson(0.5 * (hi - lo)) : ojson(nullptr);
  j["bracket_m_s"] = bracketed ? ojson{lo, hi} : ojson(nullptr);
  j["tolerance_m_s"] = o.tolerance;
  j["range_m_s"] = {o.low, o.high};
  ojson f;
  f["model"] = "v_r = a (v^p - v_bl^p)^(1/p) (Lambert & Jonas 1976)";
  if (fit) {
    f["a"] = fit->a;
    f["a_error"] = number_or_null(fit->a_error);
    f["p"] = fit->p;
    f["p_error"] = number_or_null(fit->p_error);
    f["v_bl_m_s"] = fit->v_bl;
    f["v_bl_error_m_s"] = number_or_null(fit->v_bl_error);
    f["v_bl_at_bracket_end"] = fit->v_bl_at_bound;
    f["rms_residual_m_s"] = fit->rms_residual;
    f["points"] = fit->points;
    // The curve from the limit to the fastest member.
    for (int k = 0; k <= 200; ++k) {
      const double v = fit->v_bl + (v_max - fit->v_bl) * k / 200.0;
      curve.x.push_back(v);
      curve.y.push_back((*fit)(v));
    }
  } else {
    f["note"] = fit_note;
  }
  j["fit"] = f;
  j["members"] = members;
  write_file_atomically(o.out / "ballistic.json", j.dump(2) + "\n");

  std::vector<XySeries> series{points};
  if (fit) series.push_back(curve);
  // Dots for the members, a plain line for the fit (write_xy_plot would dot
  // each of the curve's points too).
  write_xy_figure(
      {.title = bracketed ? fmt::format("Residual velocity against impact velocity; ballistic "
                                        "limit {:.1f} +- {:.1f} m/s",
                                        0.5 * (lo + hi), 0.5 * (hi - lo))
                          : std::string("Residual velocity against impact velocity; the range "
                                        "does not bracket the ballistic limit"),
       .panels = {{.x_label = "impact velocity (m/s)",
                   .y_label = "residual velocity (m/s)",
                   .series = series,
                   .include_zero = true,
                   .markers = false,
                   .height = 440}},
       .empty_note = ""},
      o.out / "residual_velocity.png");
}

}  // namespace

std::pair<double, double> parse_velocity_range(const std::string& text) {
  const auto colon = text.find(':');
  if (colon == std::string::npos)
    throw InputError(fmt::format(
        "--velocities: \"{}\" is not a range; expected LO:HI in m/s, such as 300:900", text));
  const double lo = parse_speed_option(text.substr(0, colon), "--velocities");
  const double hi = parse_speed_option(text.substr(colon + 1), "--velocities");
  if (!(lo < hi))
    throw InputError(fmt::format(
        "--velocities: \"{}\": the range's low end must be below its high end, such as 300:900",
        text));
  return {lo, hi};
}

namespace {

// A plain number is in SI units (as a TOML number is in a case file); else
// the text is a quantity with its unit.
double option_quantity(const std::string& text, Dimension d, const std::string& option) {
  try {
    std::size_t used = 0;
    const double x = std::stod(text, &used);
    if (used == text.size()) return x;
  } catch (const std::exception&) {
    // not a plain number: a quantity with its unit, or an error that says so
  }
  return parse_quantity(text, d, option);
}

}  // namespace

double parse_speed_option(const std::string& text, const std::string& option) {
  const double v = option_quantity(text, Dimension::velocity, option);
  if (!(v > 0.0) || !std::isfinite(v))
    throw InputError(fmt::format("{}: \"{}\" must be a speed above 0", option, text));
  return v;
}

double parse_time_option(const std::string& text, const std::string& option) {
  const double t = option_quantity(text, Dimension::time, option);
  if (!(t > 0.0) || !std::isfinite(t))
    throw InputError(fmt::format("{}: \"{}\" must be a time above 0", option, text));
  return t;
}

double automatic_max_time(const Case& c, double v) {
  const ProjectileSpec& p = c.projectile;
  const double length = p.shape == "cylinder" ? p.length : p.diameter;
  // Along z, at the speed toward the plate (v cos(obliquity)).
  const double path = p.gap + c.target.size[2] + length;
  return c.run.end_time + 10.0 * path / (v * -p.direction()[2]);
}

bool run_ballistic(const fs::path& case_file, const BallisticOptions& o) {
  if (!(o.tolerance >= finest_tolerance))
    throw InputError(fmt::format("--tolerance: {:g} m/s is finer than the {:g} m/s allowed",
                                 o.tolerance, finest_tolerance));
  if (o.curve_points < 1) throw InputError("--curve-points: at least 1");
  ensure_directory(o.out);
  Study study(case_file, o);
  double lo = rounded(o.low), hi = rounded(o.high);
  const int curve_points = o.curve_points;

  // The range must bracket the limit: no perforation at its low end, one at its high end.
  study.expect_after(1 + bisections(hi - lo, o.tolerance) + curve_points);
  if (!study.member(lo, "bracket")) return false;
  if (study.interrupted()) return false;
  if (study.perforated(lo)) {
    write_results(o, study, false, lo, lo, std::nullopt, "the limit lies below the range");
    std::fprintf(stderr,
                 "ballistic: the projectile perforates at %g m/s already: the ballistic limit "
                 "lies below the range; give a lower --velocities LO\n",
                 lo);
    return false;
  }
  study.expect_after(bisections(hi - lo, o.tolerance) + curve_points);
  if (!study.member(hi, "bracket") || study.interrupted()) return false;
  if (!study.perforated(hi)) {
    write_results(o, study, false, hi, hi, std::nullopt, "the limit lies above the range");
    std::fprintf(stderr,
                 "ballistic: the projectile does not perforate at %g m/s (%s): the ballistic "
                 "limit lies above the range; give a higher --velocities HI\n",
                 hi, study.members().at(hi).outcome.c_str());
    return false;
  }

  // Bisection to the tolerance.
  while (hi - lo > o.tolerance) {
    const double mid = rounded(0.5 * (lo + hi));
    if (mid <= lo || mid >= hi) break;
    study.expect_after(bisections(0.5 * (hi - lo), o.tolerance) + curve_points);
    if (!study.member(mid, "bisection") || study.interrupted()) return false;
    (study.perforated(mid) ? hi : lo) = mid;
  }

  // The curve: members spread evenly above the bracket up to the range's
  // top, or to curve_reach times the bracket's upper end if that is higher.
  const double top = std::max(rounded(o.high), rounded(curve_reach * hi));
  for (int k = 1; k <= curve_points; ++k) {
    const double v = rounded(hi + (top - hi) * k / curve_points);
    study.expect_after(static_cast<std::size_t>(curve_points - k));
    if (!study.member(v, "curve") || study.interrupted()) return false;
  }

  std::vector<double> v, vr;
  for (const auto& [speed, m] : study.members())
    if (m.perforated() && m.residual > 0.0) {
      v.push_back(speed);
      vr.push_back(m.residual);
    }
  std::optional<LambertJonasFit> fit;
  std::string note;
  if (v.size() >= 3) {
    fit = fit_lambert_jonas(v, vr, lo, hi);
  } else {
    note =
        fmt::format("{} perforating members with a residual velocity; the fit needs 3", v.size());
  }
  write_results(o, study, true, lo, hi, fit, note);
  write_ballistic_report(o.out);
  if (!o.run.quiet) {
    std::fprintf(stderr, "ballistic: limit %.1f +- %.1f m/s (bracket %g:%g)\n", 0.5 * (lo + hi),
                 0.5 * (hi - lo), lo, hi);
    if (fit)
      std::fprintf(stderr, "ballistic: v_r = %.4g (v^%.4g - %.4g^%.4g)^(1/%.4g), rms %.3g m/s\n",
                   fit->a, fit->p, fit->v_bl, fit->p, fit->p, fit->rms_residual);
  }
  return true;
}

}  // namespace lamina
