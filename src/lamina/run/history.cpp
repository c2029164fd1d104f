#include "lamina/run/history.hpp"

#include <fmt/format.h>

#include <cstddef>

#include "lamina/damage/chang_chang.hpp"

namespace lamina {

SystemState system_state(const Diagnostics& d, const Model& model) {
  const double f = model.symmetry_factor;
  SystemState s{f * d.kinetic, f * d.internal, f * d.contact, f * d.total(), f * d.momentum};
  for (const auto& plane : model.setup.planes) s.momentum[plane.axis] = 0.0;
  return s;
}

std::vector<HistoryColumn> history_table(const Model& model) {
  using S = const HistorySample&;
  std::vector<HistoryColumn> t = {
      {"time_s", "s", [](S s) { return s.time; }},
      {"dt_s", "s", [](S s) { return s.dt; }},
      {"step", "1", [](S s) { return static_cast<double>(s.step); }},
      {"kinetic_energy_J", "J", [](S s) { return s.system.kinetic; }},
      {"internal_energy_J", "J", [](S s) { return s.system.internal; }},
      {"contact_energy_J", "J", [](S s) { return s.system.contact; }},
      {"total_energy_J", "J", [](S s) { return s.system.total; }},
      {"momentum_x_kg_m_s", "kg m/s", [](S s) { return s.system.momentum.x; }},
      {"momentum_y_kg_m_s", "kg m/s", [](S s) { return s.system.momentum.y; }},
      {"momentum_z_kg_m_s", "kg m/s", [](S s) { return s.system.momentum.z; }},
      {"projectile_z_m", "m", [](S s) { return s.diagnostics.projectile_position.z; }},
      {"projectile_velocity_z_m_s", "m/s", [](S s) { return s.diagnostics.projectile_velocity.z; }},
      // The modelled part's contact force, as the whole projectile feels it.
      {"contact_force_z_N", "N",
       [](S s) { return s.symmetry_factor * s.diagnostics.contact_force.z; }},
      {"penetration_depth_m", "m", [](S s) { return s.damage.projectile.penetration_depth; }},
      {"damage_released_J", "J",
       [](S s) { return s.symmetry_factor * s.diagnostics.damage_released; }},
  };
  // Particles per damage mode, whole plate, named as the modes are.
  for (int mode = 0; mode < damage_mode_count; ++mode) {
    const auto slot = static_cast<std::size_t>(mode);
    t.push_back({std::string(damage_mode_name(mode)), "1",
                 [slot](S s) { return static_cast<double>(s.damage.counts[slot]); }});
  }
  // mm2, as the paper gives areas.
  t.push_back({"delaminated_area_mm2", "mm2", [](S s) {
                 double area = 0.0;
                 for (const auto& i : s.damage.interfaces) area += i.area * 1e6;
                 return area;
               }});
  if (model.laminate)
    for (std::size_t k = 0; k < model.laminate->interfaces.size(); ++k)
      t.push_back({fmt::format("delaminated_area_{}_mm2", model.laminate->interfaces[k].index),
                   "mm2", [k](S s) { return s.damage.interfaces.at(k).area * 1e6; }});
  return t;
}

std::vector<std::string> column_names(const std::vector<HistoryColumn>& table) {
  std::vector<std::string> names;
  names.reserve(table.size());
  for (const HistoryColumn& c : table) names.push_back(c.name);
  return names;
}

std::vector<double> history_row(const std::vector<HistoryColumn>& table,
                                const HistorySample& sample) {
  std::vector<double> row;
  row.reserve(table.size());
  for (const HistoryColumn& c : table) row.push_back(c.value(sample));
  return row;
}

std::string history_comment(const Case& c, const Model& model, std::string_view version) {
  // "; delaminated_area_0_mm2 is the 0/90 interface, ..." for a laminate.
  std::string interfaces;
  if (model.laminate)
    for (const auto& i : model.laminate->interfaces)
      interfaces += fmt::format("{} delaminated_area_{}_mm2 is the {} interface at z = {:g} mm",
                                interfaces.empty() ? ";" : ",", i.index, i.name, i.z_nominal * 1e3);
  return fmt::format(
      "lamina history of case \"{}\"; {}; SI units; energies and momentum of the "
      "whole system (the modelled part x {}); damage counts and areas of the whole "
      "plate{}",
      c.run.name, version, model.symmetry_factor, interfaces);
}

}  // namespace lamina
