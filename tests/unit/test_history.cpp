// The history table (run/history.hpp): the column names are a contract
// (docs/outputs.md), each row has one value per column, and the values are
// the whole system's, taken from the sample they name.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "lamina/run/history.hpp"
#include "lamina/setup/case_reader.hpp"
#include "lamina/setup/model.hpp"

namespace lamina {
namespace {

Model coarse_model() {
  return build_model(
      read_case(std::string(LAMINA_SOURCE_DIR) + "/cases/paper-coarse-600.toml",
                {"model.spacing=0.13 mm", "target.size=[\"4 mm\", \"4 mm\", \"1.6 mm\"]"}));
}

TEST(History, ColumnsAreTheDocumentedOnesInOrder) {
  const Model model = coarse_model();
  const std::vector<std::string> expected = {"time_s",
                                             "dt_s",
                                             "step",
                                             "kinetic_energy_J",
                                             "internal_energy_J",
                                             "contact_energy_J",
                                             "total_energy_J",
                                             "momentum_x_kg_m_s",
                                             "momentum_y_kg_m_s",
                                             "momentum_z_kg_m_s",
                                             "projectile_z_m",
                                             "projectile_velocity_z_m_s",
                                             "contact_force_z_N",
                                             "penetration_depth_m",
                                             "damage_released_J",
                                             "fiber_tension",
                                             "fiber_compression",
                                             "matrix_cracking",
                                             "matrix_crushing",
                                             "delamination",
                                             "delaminated_area_mm2",
                                             "delaminated_area_0_mm2",
                                             "delaminated_area_1_mm2"};
  EXPECT_EQ(column_names(history_table(model)), expected);
  for (const HistoryColumn& column : history_table(model))
    EXPECT_FALSE(column.unit.empty()) << column.name;
}

TEST(History, ARowHoldsTheSamplesValuesForTheWholeSystem) {
  const Model model = coarse_model();
  ASSERT_EQ(model.symmetry_factor, 4.0);  // the quarter model
  Diagnostics d;
  d.kinetic = 1.0;
  d.contact_force = {0.0, 0.0, 2.5};
  d.damage_released = 0.25;
  d.projectile_velocity = {0.0, 0.0, -600.0};
  DamageMetrics m;
  m.counts = {1, 2, 3, 4, 5};
  m.interfaces.resize(2);
  m.interfaces[0].area = 1e-6;  // 1 mm2
  m.interfaces[1].area = 3e-6;
  const HistorySample sample{.time = 2e-6,
                             .dt = 1e-9,
                             .step = 42,
                             .diagnostics = d,
                             .system = system_state(d, model),
                             .damage = m,
                             .symmetry_factor = model.symmetry_factor};
  const auto table = history_table(model);
  const std::vector<double> row = history_row(table, sample);
  ASSERT_EQ(row.size(), table.size());
  auto value = [&](const std::string& name) {
    for (std::size_t k = 0; k < table.size(); ++k)
      if (table[k].name == name) return row[k];
    ADD_FAILURE() << "no column " << name;
    return 0.0;
  };
  EXPECT_EQ(value("time_s"), 2e-6);
  EXPECT_EQ(value("step"), 42.0);
  EXPECT_EQ(value("kinetic_energy_J"), 4.0);    // the modelled part x 4
  EXPECT_EQ(value("contact_force_z_N"), 10.0);  // likewise
  EXPECT_EQ(value("damage_released_J"), 1.0);
  EXPECT_EQ(value("projectile_velocity_z_m_s"), -600.0);  // a mean: not scaled
  EXPECT_EQ(value("matrix_crushing"), 4.0);
  EXPECT_DOUBLE_EQ(value("delaminated_area_0_mm2"), 1.0);
  EXPECT_DOUBLE_EQ(value("delaminated_area_1_mm2"), 3.0);
  EXPECT_DOUBLE_EQ(value("delaminated_area_mm2"), 4.0);
}

}  // namespace
}  // namespace lamina
