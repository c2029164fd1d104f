#include "lamina/app/simulation.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "lamina/core/error.hpp"
#include "lamina/damage/chang_chang.hpp"
#include "lamina/core/version.hpp"
#include "lamina/io/atomic_file.hpp"
#include "lamina/io/case_writer.hpp"
#include "lamina/io/csv_writer.hpp"
#include "lamina/io/damage_maps.hpp"
#include "lamina/io/damage_metrics.hpp"
#include "lamina/io/units.hpp"
#include "lamina/io/vtk_writer.hpp"

namespace lamina {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::string duration_text(double s) {
  if (s < 120.0) return fmt::format("{:.0f} s", s);
  if (s < 7200.0) return fmt::format("{:.1f} min", s / 60.0);
  return fmt::format("{:.1f} h", s / 3600.0);
}

/// Whole-system values from the modelled part: energies and the momentum
/// along an axis no mirror plane cuts scale with the symmetry factor; the
/// momentum along a mirrored axis is zero by symmetry.
struct SystemState {
  double kinetic, internal, contact, total;
  Vec3 momentum;
};

SystemState system_state(const Diagnostics& d, const Model& model) {
  const double f = model.symmetry_factor;
  SystemState s{f * d.kinetic, f * d.internal, f * d.contact, f * d.total(), f * d.momentum};
  for (const auto& plane : model.setup.planes) s.momentum[plane.axis] = 0.0;
  return s;
}

const std::vector<std::string> history_columns = {
    "time_s",           "dt_s",           "step",          "kinetic_energy_J",
    "internal_energy_J", "contact_energy_J", "total_energy_J", "momentum_x_kg_m_s",
    "momentum_y_kg_m_s", "momentum_z_kg_m_s", "projectile_z_m", "projectile_velocity_z_m_s",
    "contact_force_z_N", "penetration_depth_m", "damage_released_J", "fiber_tension",
    "fiber_compression", "matrix_cracking", "matrix_crushing", "delamination",
    "delaminated_area_mm2"};

// "; delaminated_area_0_mm2 is the 0/90 interface, ..." for the history header.
std::string interface_names(const Model& model) {
  std::string out;
  if (!model.laminate) return out;
  for (const auto& i : model.laminate->interfaces)
    out += fmt::format("{} delaminated_area_{}_mm2 is the {} interface at z = {:g} mm",
                       out.empty() ? ";" : ",", i.index, i.name, i.z_nominal * 1e3);
  return out;
}

}  // namespace

std::string version_string() {
  return fmt::format("lamina {} ({}, {})", version, git_describe, build_type);
}

std::string describe_model(const Case& c, int threads) {
  if (threads > 0) omp_set_num_threads(threads);
  Model model = build_model(c);
  Solver solver(model.setup, model.store);
  const auto& p = solver.particles();
  const double dt = solver.stable_time_step();
  const std::size_t list_bytes =
      (solver.neighbours().body.index.capacity() + solver.neighbours().contact.index.capacity() +
       2 * solver.neighbours().body.offset.capacity()) *
      sizeof(std::uint32_t);
  const double bytes = static_cast<double>(p.bytes() + list_bytes);
  std::string out;
  out += fmt::format("case            {}\n", c.run.name);
  out += fmt::format("source          {}\n", c.source.empty() ? "(built in code)" : c.source);
  out += fmt::format("symmetry        {} (x{} to the whole system)\n", to_string(c.model.symmetry),
                     model.symmetry_factor);
  out += fmt::format("spacing         {}   h = {} x spacing, kernel {}\n",
                     format_quantity(c.model.spacing, Dimension::length), c.model.smoothing_ratio,
                     to_string(c.model.kernel));
  out += fmt::format("plate as built  {} x {} x {} (whole plate)\n",
                     format_quantity(model.plate_size[0], Dimension::length),
                     format_quantity(model.plate_size[1], Dimension::length),
                     format_quantity(model.plate_size[2], Dimension::length));
  for (const auto& b : model.bodies)
    out += fmt::format("body            {:<10} {:>9} particles  material {:<12} mass {:.4g} kg{}\n",
                       b.name, b.particles, b.material, b.mass,
                       b.held ? fmt::format("  ({} held)", b.held) : "");
  out += fmt::format("particles       {} owned + {} mirror ghosts\n", p.owned(), p.ghosts());
  out += fmt::format("neighbours      {:.1f} per particle (within the body), {} contact pairs\n",
                     solver.neighbours().body.mean_neighbours(), solver.neighbours().contact.pairs());
  for (const auto& m : model.setup.materials)
    out += fmt::format("material        {:<12} wave speed {}  ({})\n", m.spec.name,
                       format_quantity(m.wave_speed, Dimension::velocity), m.spec.description);
  out += fmt::format("time step       {} (CFL {})\n", format_quantity(dt, Dimension::time), c.run.cfl);
  out += fmt::format("end time        {}  ~{} steps, {} output frames\n",
                     format_quantity(c.run.end_time, Dimension::time),
                     static_cast<long>(std::ceil(c.run.end_time / dt)),
                     static_cast<long>(std::floor(c.run.end_time / c.run.output_interval + 1e-9)) + 1);
  out += fmt::format("memory          {:.1f} MB ({:.0f} bytes per particle)\n", bytes / 1e6,
                     bytes / static_cast<double>(p.owned()));
  if (model.laminate) {
    out += fmt::format("laminate        {} plies, {} particle layers, {} interlayers ({})\n",
                       model.layup->angles.size(), model.laminate->layers.size(),
                       model.laminate->interfaces.size(), c.laminate.layup);
    for (const auto& w : model.laminate->warnings) out += fmt::format("warning         {}\n", w);
  }
  return out;
}

RunResult run_simulation(const Case& c, const RunOptions& options) {
  if (options.threads > 0) omp_set_num_threads(options.threads);
  const int threads = omp_get_max_threads();
  const auto wall0 = Clock::now();
  ensure_directory(options.out);
  write_file_atomically(options.out / "case.resolved.toml",
                        write_case_toml(c, fmt::format("resolved by {}", version_string())));

  Model model = build_model(c);
  if (model.laminate && !options.quiet)
    for (const auto& w : model.laminate->warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  Solver solver(model.setup, model.store);

  PvdWriter pvd(options.out / "particles.pvd");
  std::vector<std::string> columns = history_columns;
  if (model.laminate)
    for (const auto& i : model.laminate->interfaces)
      columns.push_back(fmt::format("delaminated_area_{}_mm2", i.index));
  CsvWriter history(options.out / "history.csv", columns,
                    fmt::format("lamina history of case \"{}\"; {}; SI units; energies and momentum "
                                "of the whole system (the modelled part x {}); damage counts and "
                                "areas of the whole plate{}",
                                c.run.name, version_string(), model.symmetry_factor,
                                interface_names(model)));

  const Diagnostics d0 = solver.diagnostics();
  const SystemState s0 = system_state(d0, model);
  double worst_energy_error = 0.0;
  std::size_t frame = 0;
  double last_dt = 0.0;

  auto record = [&]() {
    const Diagnostics d = solver.diagnostics();
    const SystemState s = system_state(d, model);
    const DamageMetrics m = measure_damage(solver.particles(), model);
    double area = 0.0;
    for (const auto& i : m.interfaces) area += i.area * 1e6;
    std::vector<double> row = {solver.time(), last_dt, static_cast<double>(solver.steps()),
                               s.kinetic, s.internal, s.contact, s.total, s.momentum.x,
                               s.momentum.y, s.momentum.z, d.projectile_position.z,
                               d.projectile_velocity.z, model.symmetry_factor * d.contact_force.z,
                               m.projectile.penetration_depth,
                               model.symmetry_factor * d.damage_released};
    for (auto count : m.counts) row.push_back(static_cast<double>(count));
    row.push_back(area);
    for (const auto& i : m.interfaces) row.push_back(i.area * 1e6);
    history.add_row(row);
    history.flush();
    if (c.output.vtk) {
      pvd.write_frame(frame, solver.time(), owned_positions(solver.particles()),
                      particle_fields(solver.particles()));
    }
    ++frame;
  };
  record();

  // Damage maps at the requested times after first contact (at gap / speed).
  const double contact_time = c.projectile.gap / c.projectile.velocity;
  std::vector<double> map_times;
  if (c.output.maps)
    for (double t : c.output.map_times)
      if (contact_time + t <= c.run.end_time * (1.0 + 1e-12)) map_times.push_back(contact_time + t);
  std::sort(map_times.begin(), map_times.end());
  std::size_t next_map = 0;
  std::vector<std::string> map_files;
  auto draw_maps = [&](double after_contact) {
    MapOptions map_options;
    map_options.title = fmt::format("{}: {:g} m/s, {:.2f} us after contact", c.run.name,
                                    c.projectile.velocity, after_contact * 1e6);
    map_options.deformed = c.output.deformed_maps;
    const auto files = write_damage_maps(solver.particles(), model, options.out / "maps",
                                         fmt::format("t{:.2f}us", after_contact * 1e6), map_options);
    for (const auto& f : files) map_files.push_back(std::filesystem::relative(f, options.out).string());
  };

  RunResult result;
  double next_output = c.run.output_interval;
  double next_progress = c.run.progress_interval;
  const double dt0 = solver.stable_time_step();
  try {
    while (c.run.end_time - solver.time() > 1e-12 * c.run.end_time) {
      if (c.run.max_steps > 0 && solver.steps() >= c.run.max_steps) break;
      if (options.stop_requested && options.stop_requested->load()) {
        result.status = RunStatus::interrupted;
        result.message = fmt::format("interrupted at t = {} (step {})",
                                     format_quantity(solver.time(), Dimension::time), solver.steps());
        break;
      }
      // Land exactly on output times and on the end time.
      double target = std::min(next_output, c.run.end_time);
      if (next_map < map_times.size()) target = std::min(target, map_times[next_map]);
      const double stable = solver.stable_time_step();
      double max_dt = target - solver.time();
      // Avoid a sliver of a step just before the target: split the rest evenly.
      if (max_dt > stable && max_dt < 2.0 * stable) max_dt = 0.5 * max_dt;
      last_dt = solver.step(max_dt);
      if (last_dt < 1e-6 * dt0)
        throw InstabilityError(fmt::format(
            "the time step collapsed to {} (from {} at the start) at t = {} (step {})",
            format_quantity(last_dt, Dimension::time), format_quantity(dt0, Dimension::time),
            format_quantity(solver.time(), Dimension::time), solver.steps()));
      const SystemState s = system_state(solver.diagnostics(), model);
      worst_energy_error = std::max(worst_energy_error, std::abs(s.total - s0.total) / s0.total);
      if (solver.time() >= next_output * (1.0 - 1e-12)) {
        record();
        while (next_output <= solver.time() * (1.0 + 1e-12)) next_output += c.run.output_interval;
      }
      while (next_map < map_times.size() && solver.time() >= map_times[next_map] * (1.0 - 1e-12)) {
        draw_maps(map_times[next_map] - contact_time);
        ++next_map;
      }
      const double wall = seconds_since(wall0);
      if (!options.quiet && wall >= next_progress) {
        const double fraction = solver.time() / c.run.end_time;
        std::fprintf(stderr, "t = %s / %s  step %ld  dt %s  elapsed %s  left ~%s\n",
                     format_quantity(solver.time(), Dimension::time).c_str(),
                     format_quantity(c.run.end_time, Dimension::time).c_str(), solver.steps(),
                     format_quantity(last_dt, Dimension::time).c_str(), duration_text(wall).c_str(),
                     duration_text(wall * (1.0 - fraction) / std::max(fraction, 1e-9)).c_str());
        next_progress = wall + c.run.progress_interval;
      }
    }
  } catch (const InstabilityError& e) {
    result.status = RunStatus::unstable;
    result.message = e.what();
  }
  // The last state, unless the last step was already written.
  if (result.status != RunStatus::unstable &&
      history.rows() > 0 && history.value(history.rows() - 1, 0) != solver.time())
    record();

  const Diagnostics d = solver.diagnostics();
  const SystemState s = system_state(d, model);
  double conserved0 = 0.0, drift = 0.0;
  for (int a = 0; a < 3; ++a) {
    conserved0 += s0.momentum[a] * s0.momentum[a];
    drift += (s.momentum[a] - s0.momentum[a]) * (s.momentum[a] - s0.momentum[a]);
  }
  nlohmann::ordered_json j;
  j["case"] = c.run.name;
  j["version"] = version_string();
  j["status"] = result.status == RunStatus::completed     ? "completed"
                : result.status == RunStatus::unstable    ? "unstable"
                                                          : "interrupted";
  if (!result.message.empty()) j["message"] = result.message;
  j["warnings"] = model.laminate ? model.laminate->warnings : std::vector<std::string>{};
  j["particles"] = solver.particles().owned();
  j["ghosts"] = solver.particles().ghosts();
  for (const auto& b : model.bodies) j["particles_per_body"][b.name] = b.particles;
  j["symmetry"] = to_string(c.model.symmetry);
  j["symmetry_factor"] = model.symmetry_factor;
  j["steps"] = solver.steps();
  j["time"] = solver.time();
  j["end_time"] = c.run.end_time;
  j["wall_seconds"] = seconds_since(wall0);
  j["threads"] = threads;
  j["particle_steps_per_second"] =
      static_cast<double>(solver.particles().owned()) * static_cast<double>(solver.steps()) /
      std::max(seconds_since(wall0), 1e-9);
  j["mean_neighbours"] = solver.neighbours().body.mean_neighbours();
  j["neighbour_rebuilds"] = solver.neighbour_rebuilds();
  j["correction_fallbacks"] = solver.correction_fallbacks();
  j["energy"]["initial_J"] = s0.total;
  j["energy"]["final_J"] = s.total;
  j["energy"]["kinetic_J"] = s.kinetic;
  j["energy"]["internal_J"] = s.internal;
  j["energy"]["contact_J"] = s.contact;
  j["energy_balance_error"] = std::abs(s.total - s0.total) / s0.total;
  j["energy_balance_error_max"] = worst_energy_error;
  j["momentum_drift"] = conserved0 > 0.0 ? std::sqrt(drift / conserved0) : 0.0;
  j["projectile"]["mass_kg"] = model.symmetry_factor * d.projectile_mass;
  j["projectile"]["initial_velocity"] = d0.projectile_velocity.z;
  j["projectile"]["final_velocity"] = d.projectile_velocity.z;
  j["projectile"]["final_z"] = d.projectile_position.z;
  j["energy"]["damage_released_J"] = model.symmetry_factor * d.damage_released;
  const DamageMetrics metrics = measure_damage(solver.particles(), model);
  auto measured = to_json(metrics);
  for (auto& [key, value] : measured["projectile_extra"].items()) j["projectile"][key] = value;
  j["damage"] = measured["damage"];
  j["outputs"]["frames"] = frame;
  j["outputs"]["vtk"] = c.output.vtk ? "particles.pvd" : "";
  j["outputs"]["history"] = "history.csv";
  j["outputs"]["case"] = "case.resolved.toml";
  j["outputs"]["maps"] = map_files;
  if (c.output.maps && c.output.history) {
    write_history_plot(options.out / "history.csv", options.out / "history.png",
                       fmt::format("{}: {:g} m/s", c.run.name, c.projectile.velocity));
    j["outputs"]["history_plot"] = "history.png";
  }
  write_file_atomically(options.out / "summary.json", j.dump(2) + "\n");
  return result;
}

}  // namespace lamina
