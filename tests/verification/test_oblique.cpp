// Oblique impact and the rigid wall (issue 22): momentum conserved to
// round-off in an oblique full model, and a ball bouncing off the rigid wall
// with its energy kept and no particle through the wall. (The half model of
// an oblique impact against its full one: tests/verification/test_oblique_half.cpp.)
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>

#include "../unit/shell.hpp"
#include "../unit/temp_dir.hpp"
#include "impact.hpp"

namespace lamina::testing {
namespace {

TEST(ObliqueTest, MomentumConservedToRoundOff) {
  // A full model without held edges: nothing external acts.
  Case c = small_impact_case(300.0, Symmetry::full);
  c.projectile.obliquity = 30.0;
  Model m = build_model(c);
  Solver solver(m.setup, m.store);
  const auto samples = run_samples(solver, 2.0e-6, 10);
  const Vec3 p0 = samples.front().d.momentum;
  EXPECT_NEAR(p0.x / -p0.z, std::tan(30.0 * std::numbers::pi / 180.0), 1e-12);
  double worst = 0.0;
  for (const auto& s : samples) worst = std::max(worst, norm(s.d.momentum - p0) / norm(p0));
  std::printf(
      "oblique momentum: P0 = (%.6e, %.6e, %.6e) kg m/s, worst relative drift %.3e over "
      "%ld steps\n",
      p0.x, p0.y, p0.z, worst, solver.steps());
  EXPECT_LT(worst, 1e-12);
  // The impact happened: the ball lost speed along z, and kept some along x.
  const Vec3 v = samples.back().d.projectile_velocity;
  EXPECT_GT(v.z, -0.98 * 300.0 * std::cos(30.0 * std::numbers::pi / 180.0));
  EXPECT_GT(v.x, 0.0);
}

// A steel ball dropped onto the rigid wall at low speed, quarter model.
Case wall_case(double velocity) {
  Case c;
  c.run.name = "wall";
  c.run.end_time = 2.0e-6;
  c.run.output_interval = 0.5e-6;
  c.model.spacing = 0.1e-3;
  c.model.symmetry = Symmetry::quarter;
  c.projectile.diameter = 1.0e-3;
  c.projectile.velocity = velocity;
  c.projectile.material = "steel";
  c.target.shape = "rigid_wall";
  return c;
}

TEST(RigidWallTest, BallBouncesOffWithEnergyKeptAndNoneThrough) {
  Model m = build_model(wall_case(50.0));
  ASSERT_EQ(m.bodies.size(), 2u);
  EXPECT_EQ(m.bodies[1].particles, 0u);
  Solver solver(m.setup, m.store);
  const double e0 = solver.diagnostics().total();
  double worst = 0.0, lowest = 1.0, peak_force = 0.0, min_force = 0.0;
  while (solver.time() < 2.0e-6) {
    solver.step();
    const Diagnostics d = solver.diagnostics();
    worst = std::max(worst, std::abs(d.total() - e0) / e0);
    peak_force = std::max(peak_force, d.contact_force.z);
    min_force = std::min(min_force, d.contact_force.z);
    const ParticleStore& s = solver.particles();
    for (std::size_t i = 0; i < s.owned(); ++i) lowest = std::min(lowest, s.position[i].z);
  }
  const Diagnostics d = solver.diagnostics();
  std::printf(
      "rigid wall: E0 %.6e J, worst relative energy error %.3e over %ld steps; rebound "
      "%.3f m/s of 50 (kinetic %.3f, internal %.3f, contact %.3g of E0); lowest centre "
      "%.4f dp above the wall; peak force %.3f N\n",
      e0, worst, solver.steps(), d.projectile_velocity.z, d.kinetic / e0, d.internal / e0,
      d.contact / e0, lowest / 0.1e-3, peak_force);
  EXPECT_LT(worst, 0.01);  // as ImpactTest.EnergyOfElasticImpactWithinOnePercent
  EXPECT_GT(lowest, 0.0);  // no particle centre reached the wall
  EXPECT_GE(min_force, 0.0);
  EXPECT_EQ(d.contact, 0.0);  // it has left the wall
  // Rebound: an elastic ball keeps most of its speed; what it loses is its
  // vibration and the artificial viscosity's heat (Hunter 1957: the wave
  // energy at this speed is well under 10 %).
  EXPECT_GT(d.projectile_velocity.z, 0.8 * 50.0);
  EXPECT_LT(d.projectile_velocity.z, 50.0);
}

// The mirror wall (target.wall = "mirror") is the symmetric impact of the
// body on its own image, so a flat face that meets it stops dead and carries
// the uniaxial-strain impact stress rho0 c_L V (the Hugoniot of a weak shock,
// docs/physics.md 8, with the elastic deviator: c_L^2 = c0^2 + 4G / 3 rho0).
// A wide flat cylinder at 50 m/s, sampled near the axis behind the wave
// front before the lateral release or the back face's reflection reaches it.
// The penalty wall's figures are printed beside them (docs/numerics.md).
TEST(RigidWallTest, MirrorWallStopsAFlatFaceWithTheImpactStressOfASymmetricImpact) {
  for (const WallModel wall : {WallModel::mirror, WallModel::penalty}) {
    Case c = wall_case(50.0);
    c.model.spacing = 0.05e-3;
    c.projectile.shape = "cylinder";
    c.projectile.nose = NoseShape::flat;
    c.projectile.diameter = 3.0e-3;
    c.projectile.length = 1.0e-3;
    c.target.wall = wall;
    Model m = build_model(c);
    Solver solver(m.setup, m.store);
    const double rho0 = solver.particles().density[0];
    const double cl = solver.particles().sound_speed[0];
    // The front runs c_L t = 0.47 mm up the 1 mm rod by 80 ns; the release
    // from the rim (r = 1.5 mm) as far in.
    while (solver.time() < 80e-9) solver.step();
    const ParticleStore& s = solver.particles();
    double szz = 0.0, vz = 0.0, lowest = 1.0;
    int count = 0;
    for (std::size_t i = 0; i < s.owned(); ++i) {
      lowest = std::min(lowest, s.position[i].z);
      const double r = std::hypot(s.position[i].x, s.position[i].y);
      if (r < 0.5e-3 && s.position[i].z < 0.25e-3) {
        szz += s.stress[i].zz;
        vz += s.velocity[i].z;
        ++count;
      }
    }
    ASSERT_GT(count, 0);
    szz /= count;
    vz /= count;
    const double expected = -rho0 * cl * 50.0;
    std::printf(
        "%s wall at 80 ns (%ld steps): sigma_zz %.4f GPa against -rho0 c_L V %.4f GPa (%+.2f "
        "%%), v_z %.3f m/s of -50, lowest centre %.3f dp above the wall (%d particles)\n",
        to_string(wall).c_str(), solver.steps(), szz / 1e9, expected / 1e9,
        100.0 * (szz / expected - 1.0), vz, lowest / c.model.spacing, count);
    if (wall != WallModel::mirror) continue;
    // Within the weak shock's nonlinearity (s u_p / c0 = 1.6 % at 50 m/s).
    EXPECT_NEAR(szz / expected, 1.0, 0.03);
    EXPECT_LT(std::abs(vz), 0.03 * 50.0);
    EXPECT_GT(lowest, 0.0);  // no particle centre crossed the plane
  }
}

TEST(RigidWallTest, CylinderOfThePapersSteelRunsWithoutATarget) {
  // The program end to end: outputs, maps switched off by the wall, summary
  // with zero damage and the new projectile keys.
  const auto dir = temp_dir("rigid_wall", "cylinder");
  const auto file = dir / "case.toml";
  std::ofstream(file) << R"([run]
name = "wall-cylinder"
end_time = "1.5 us"
output_interval = "0.5 us"
[model]
spacing = "0.125 mm"
symmetry = "half"
mirror_plane = "x"
[projectile]
shape = "cylinder"
diameter = "1 mm"
length = "1 mm"
velocity = "50 m/s"
material = "steel"
obliquity = 20
obliquity_plane = "yz"
[target]
shape = "rigid_wall"
)";
  const auto r = shell(std::string(LAMINA_BINARY) + " run " + file.string() + " --out " +
                       (dir / "out").string() + " --threads 2 --quiet --overwrite");
  ASSERT_EQ(r.code, 0) << r.output;
  std::ifstream in(dir / "out" / "summary.json");
  const auto j = nlohmann::json::parse(in);
  for (const char* mode :
       {"fiber_tension", "fiber_compression", "matrix_cracking", "matrix_crushing", "delamination"})
    EXPECT_EQ(j["damage"]["counts"][mode].get<int>(), 0) << mode;
  const auto& p = j["projectile"];
  const auto v = p["residual_velocity_vector_m_s"];
  EXPECT_EQ(v[0].get<double>(), 0.0);  // normal to the mirror plane x = 0
  EXPECT_GT(v[1].get<double>(), 0.0);  // frictionless: the tangential speed stays
  EXPECT_GT(v[2].get<double>(), 0.0);  // bounced
  EXPECT_NEAR(v[1].get<double>(), 50.0 * std::sin(20.0 * std::numbers::pi / 180.0), 2.0);
  EXPECT_GT(p["exit_angle_deg"].get<double>(), 0.0);
  EXPECT_LT(j["energy_balance_error_max"].get<double>(), 0.02);
  EXPECT_TRUE(j["outputs"]["maps"].empty());
}

}  // namespace
}  // namespace lamina::testing
