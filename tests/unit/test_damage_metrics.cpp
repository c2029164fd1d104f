#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "lamina/damage/chang_chang.hpp"
#include "lamina/io/case_reader.hpp"
#include "lamina/io/damage_metrics.hpp"
#include "lamina/solver/model.hpp"

namespace lamina {
namespace {

// The coarse reference case of physics.md 1 (cases/paper-coarse-600.toml); the
// tests shrink its plate to 4 x 4 x 1.6 mm (small_model): 26 x 26 x 10
// particles of 0.16 mm in the whole plate, layer 2 the upper (0/90) interlayer,
// layer 7 the lower (90/0) one.
constexpr const char* reference_case = R"(
[run]
name = "metrics"
end_time = "4 us"
output_interval = "0.4 us"

[model]
spacing = "0.16 mm"
symmetry = "quarter"

[projectile]
diameter = "1.5 mm"
velocity = "600 m/s"
material = "steel"

[target]
size = ["18 mm", "18 mm", "1.6 mm"]

[laminate]
layup = "[0_4/90_4]s"
ply_thickness = "0.1 mm"
ply_material = "t700s_2521r"
interlayer_material = "epoxy"
)";

// The same small plate without a laminate: a steel plate of 10 layers.
constexpr const char* plain_case = R"(
[run]
name = "plain"
end_time = "4 us"
output_interval = "0.4 us"

[model]
spacing = "0.16 mm"
symmetry = "quarter"

[projectile]
diameter = "1.5 mm"
velocity = "600 m/s"
material = "steel"

[target]
size = ["4 mm", "4 mm", "1.6 mm"]
material = "steel"
)";

constexpr double dp = 0.16e-3;
constexpr double mm = 1e-3;
constexpr int top_layer = 0, upper_interlayer = 2, lower_interlayer = 7, bottom_layer = 9;

Model small_model(const std::string& symmetry, const char* text = reference_case) {
  const std::vector<std::string> overrides{"target.size=[0.004, 0.004, 0.0016]",
                                           "model.symmetry=" + symmetry};
  return build_model(parse_case(text, "test.toml", overrides));
}

// Lattice indices of an initial position: x = (i + 0.5) dp (i may be negative),
// z = -(k + 0.5) dp.
long cell(double x) { return std::lround(std::floor(x / dp)); }
int layer(const Vec3& x0) { return static_cast<int>(std::lround(-x0.z / dp - 0.5)); }

// OR `flags(i, j, k)` into the damage of every target particle at lattice cell
// (i, j) of layer k.
void mark(Model& model, const std::function<std::uint8_t(long, long, int)>& flags) {
  ParticleStore& s = model.store;
  for (std::size_t p = 0; p < s.owned(); ++p) {
    if (s.body[p] != 1) continue;
    const Vec3& x0 = s.initial_position[p];
    s.damage[p] |= flags(cell(x0.x), cell(x0.y), layer(x0));
  }
}

// The cell index i of the image of a quarter-model cell across x = 0.
long mirrored(long i) { return -i - 1; }

// A pattern that is mirror-symmetric about x = 0 and y = 0, so the full model
// with it is the whole plate of the quarter model with it.
std::uint8_t symmetric_pattern(long i, long j, int k) {
  const long a = i < 0 ? mirrored(i) : i, b = j < 0 ? mirrored(j) : j;  // quarter cell
  std::uint8_t f = 0;
  if (k == top_layer && a < 3 && b < 2) f |= fiber_tension;
  if (k == top_layer && a < 6 && b < 1) f |= matrix_cracking;
  if (k == 1 && a < 1 && b < 1) f |= fiber_compression | matrix_crushing;
  if (k == upper_interlayer && a < 4 && b < 2) f |= delamination;
  if (k == lower_interlayer && a < 2 && b < 5) f |= delamination;
  if (k == bottom_layer && a >= 2 && a < 4 && b < 3) f |= matrix_cracking;
  if (k == bottom_layer && a < 1 && b < 1) f |= fiber_tension;
  return f;
}

std::size_t count(const ModeCounts& c, DamageMode mode) {
  for (int m = 0; m < damage_mode_count; ++m)
    if (damage_mode_flag(m) == mode) return c[static_cast<std::size_t>(m)];
  return std::numeric_limits<std::size_t>::max();
}

TEST(DamageMetricsTest, ModelledCountsTimesFourInQuarterEqualFullModelCounts) {
  Model quarter = small_model("quarter");
  Model full = small_model("full");
  mark(quarter, symmetric_pattern);
  mark(full, symmetric_pattern);
  const DamageMetrics q = measure_damage(quarter.store, quarter);
  const DamageMetrics f = measure_damage(full.store, full);

  // Quarter cells: fibre tension 3 x 2 (top) + 1 (bottom), compression 1,
  // cracking 6 (top) + 2 x 3 (bottom), crushing 1, delamination 4 x 2 + 2 x 5.
  EXPECT_EQ(count(q.counts, fiber_tension), 4u * 7u);
  EXPECT_EQ(count(q.counts, fiber_compression), 4u * 1u);
  EXPECT_EQ(count(q.counts, matrix_cracking), 4u * 12u);
  EXPECT_EQ(count(q.counts, matrix_crushing), 4u * 1u);
  EXPECT_EQ(count(q.counts, delamination), 4u * 18u);
  EXPECT_EQ(q.counts, f.counts);

  // Interlayers are not in the per-ply counts. 16 plies of 0.1 mm on 10 layers
  // of 0.16 mm: layer 0 (z = -0.08 mm) is in ply 0, layer 1 (-0.24 mm) in
  // ply 2, layer 9 (-1.52 mm) in ply 15.
  ASSERT_EQ(q.per_ply.size(), 16u);
  std::size_t ply_delamination = 0;
  for (const PlyDamage& p : q.per_ply) ply_delamination += count(p.counts, delamination);
  EXPECT_EQ(ply_delamination, 0u);
  EXPECT_EQ(q.per_ply[0].angle, 0.0);
  EXPECT_EQ(q.per_ply[4].angle, 90.0);
  EXPECT_EQ(count(q.per_ply[0].counts, fiber_tension), 4u * 6u);
  EXPECT_EQ(count(q.per_ply[2].counts, fiber_compression), 4u * 1u);
  EXPECT_EQ(count(q.per_ply[1].counts, fiber_compression), 0u);
  EXPECT_EQ(count(q.per_ply[15].counts, matrix_cracking), 4u * 6u);
  for (std::size_t p = 0; p < 16; ++p) EXPECT_EQ(q.per_ply[p].counts, f.per_ply[p].counts) << p;

  // Every other number agrees as well, to the last digit of the JSON.
  EXPECT_EQ(to_json(q)["damage"].dump(), to_json(f)["damage"].dump());
}

TEST(DamageMetricsTest, InterfaceAreaIsDelaminatedParticlesTimesSpacingSquaredWholePlate) {
  Model model = small_model("quarter");
  // k = 5 delaminated interlayer particles of the upper interface.
  mark(model, [](long i, long j, int k) -> std::uint8_t {
    return k == upper_interlayer && j == 0 && i < 5 ? delamination : 0;
  });
  const DamageMetrics m = measure_damage(model.store, model);
  ASSERT_EQ(m.interfaces.size(), 2u);
  EXPECT_EQ(m.interfaces[0].name, "0/90");
  EXPECT_EQ(m.interfaces[1].name, "90/0");
  EXPECT_NEAR(m.interfaces[0].z, -0.4 * mm, 1e-12);
  EXPECT_NEAR(m.interfaces[1].z, -1.2 * mm, 1e-12);
  EXPECT_EQ(m.interfaces[0].particles, 20u);
  EXPECT_NEAR(m.interfaces[0].area, 5 * dp * dp * 4, 1e-18);
  EXPECT_EQ(m.interfaces[1].particles, 0u);
  EXPECT_EQ(m.interfaces[1].area, 0.0);
  EXPECT_EQ(m.interfaces[1].extent_x, 0.0);
  EXPECT_EQ(m.interfaces[1].extent_y, 0.0);

  const auto j = to_json(m)["damage"]["interfaces"];
  EXPECT_NEAR(j[0]["area_mm2"].get<double>(), 20 * 0.16 * 0.16, 1e-12);
  EXPECT_NEAR(j[0]["z_mm"].get<double>(), -0.4, 1e-12);
}

TEST(DamageMetricsTest, ExtentsAreWholePlateMaxMinusMinPlusSpacing) {
  // The row x in [dp/2, 5.5 dp] at y = dp/2 of the lower interlayer: in the
  // quarter model its images span x in [-5.5 dp, 5.5 dp], y = +-dp/2, so the
  // whole plate's extents are 11 dp + dp and dp + dp.
  auto row = [](long i, long j, int k) -> std::uint8_t {
    return k == lower_interlayer && j == 0 && i >= 0 && i < 6 ? delamination : 0;
  };
  Model quarter = small_model("quarter");
  mark(quarter, row);
  const DamageMetrics q = measure_damage(quarter.store, quarter);
  EXPECT_NEAR(q.interfaces[1].extent_x, 12 * dp, 1e-12);
  EXPECT_NEAR(q.interfaces[1].extent_y, 2 * dp, 1e-12);
  EXPECT_EQ(q.interfaces[0].extent_x, 0.0);
  // The row lies next to y = 0: all of it is in the P-section; only its
  // x = dp/2 particle (and image) is next to x = 0, in the N-section.
  EXPECT_NEAR(q.interfaces[1].p_section, 12 * dp, 1e-12);
  EXPECT_NEAR(q.interfaces[1].n_section, 2 * dp, 1e-12);
  EXPECT_EQ(q.interfaces[0].p_section, 0.0);
  const auto sections = to_json(q)["damage"]["sections"];
  EXPECT_NEAR(sections["p_delamination_mm"].get<double>(), 12 * dp * 1e3, 1e-9);
  EXPECT_NEAR(sections["n_delamination_mm"].get<double>(), 2 * dp * 1e3, 1e-9);

  // The same row in a full model has no images: 5 dp + dp by dp.
  Model full = small_model("full");
  mark(full, row);
  const DamageMetrics f = measure_damage(full.store, full);
  EXPECT_NEAR(f.interfaces[1].extent_x, 6 * dp, 1e-12);
  EXPECT_NEAR(f.interfaces[1].extent_y, 1 * dp, 1e-12);
  EXPECT_EQ(f.interfaces[1].particles, 6u);

  // A half model mirrors y only.
  Model half = small_model("half");
  mark(half, row);
  const DamageMetrics h = measure_damage(half.store, half);
  EXPECT_NEAR(h.interfaces[1].extent_x, 6 * dp, 1e-12);
  EXPECT_NEAR(h.interfaces[1].extent_y, 2 * dp, 1e-12);
  EXPECT_EQ(h.interfaces[1].particles, 12u);
}

TEST(DamageMetricsTest, ACrackAcrossTheMirrorPlanesCountsOnceSeparateOnesApart) {
  // Along x from the centre on the y = dp/2 row: with its images one straight
  // crack through both mirror planes.
  Model through = small_model("quarter");
  mark(through, [](long i, long j, int k) -> std::uint8_t {
    return k == bottom_layer && j == 0 && i < 6 ? matrix_cracking : 0;
  });
  const DamageMetrics a = measure_damage(through.store, through);
  EXPECT_EQ(a.back_face.matrix_cracks, 1u);
  EXPECT_NEAR(a.back_face.matrix_extent_x, 12 * dp, 1e-12);
  EXPECT_NEAR(a.back_face.matrix_extent_y, 2 * dp, 1e-12);
  EXPECT_EQ(a.front_face.matrix_cracks, 0u);
  EXPECT_EQ(a.front_face.matrix_extent_x, 0.0);

  // Starting at x = 3.5 dp: the image across x = 0 is a second crack.
  Model apart = small_model("quarter");
  mark(apart, [](long i, long j, int k) -> std::uint8_t {
    return k == bottom_layer && j == 0 && i >= 3 && i < 6 ? matrix_crushing : 0;
  });
  const DamageMetrics b = measure_damage(apart.store, apart);
  EXPECT_EQ(b.back_face.matrix_cracks, 2u);
  EXPECT_NEAR(b.back_face.matrix_extent_x, 12 * dp, 1e-12);

  // In a full model: two parallel rows one cell apart are two cracks; cells
  // that touch only at a corner are one (8-connectivity).
  Model two = small_model("full");
  mark(two, [](long i, long j, int k) -> std::uint8_t {
    return k == bottom_layer && (j == 0 || j == 2) && i >= 0 && i < 6 ? matrix_cracking : 0;
  });
  EXPECT_EQ(measure_damage(two.store, two).back_face.matrix_cracks, 2u);
  Model diagonal = small_model("full");
  mark(diagonal, [](long i, long j, int k) -> std::uint8_t {
    return k == bottom_layer && i == j && i >= -3 && i < 3 ? matrix_cracking : 0;
  });
  EXPECT_EQ(measure_damage(diagonal.store, diagonal).back_face.matrix_cracks, 1u);

  // Matrix damage one layer above the back face is not on it.
  Model inner = small_model("quarter");
  mark(inner, [](long i, long j, int k) -> std::uint8_t {
    return k == bottom_layer - 1 && j == 0 && i < 6 ? matrix_cracking : 0;
  });
  EXPECT_EQ(measure_damage(inner.store, inner).back_face.matrix_cracks, 0u);
}

TEST(DamageMetricsTest, FibreBreaksCountFaceLayerParticlesWholePlate) {
  Model model = small_model("quarter");
  mark(model, [](long i, long j, int k) -> std::uint8_t {
    if (k == bottom_layer && j == 0 && i < 2) return fiber_tension;
    if (k == bottom_layer && j == 1 && i == 0) return fiber_tension | fiber_compression;
    if (k == bottom_layer - 1 && j < 3 && i < 3) return fiber_compression;
    if (k == top_layer && j == 4 && i == 4) return fiber_compression | matrix_crushing;
    return 0;
  });
  const DamageMetrics m = measure_damage(model.store, model);
  EXPECT_EQ(m.back_face.fiber_broken, 4u * 3u);
  EXPECT_EQ(m.front_face.fiber_broken, 4u * 1u);
  EXPECT_EQ(m.front_face.matrix_cracks, 4u);  // one cell and its three images
  EXPECT_NEAR(m.front_face.matrix_extent_x, 10 * dp, 1e-12);  // 4.5 dp - (-4.5 dp) + dp
  EXPECT_EQ(count(m.counts, fiber_compression), 4u * (1u + 9u + 1u));
}

TEST(DamageMetricsTest, CraterDepthIsTheLargestFrontFaceSinkAndWidthItsHalfDepthExtent) {
  Model model = small_model("quarter");
  ParticleStore& s = model.store;
  for (std::size_t p = 0; p < s.owned(); ++p) {
    if (s.body[p] != 1) continue;
    const Vec3& x0 = s.initial_position[p];
    const long i = cell(x0.x), j = cell(x0.y);
    const int k = layer(x0);
    if (k == top_layer && i == 0 && j == 0) s.position[p].z -= 0.30 * mm;
    if (k == top_layer && i < 2 && j < 2 && i + j > 0) s.position[p].z -= 0.20 * mm;
    if (k == top_layer && i == 2 && j == 0) s.position[p].z -= 0.10 * mm;  // under half depth
    if (k == top_layer && i == 5 && j == 5) s.position[p].z += 0.50 * mm;  // bulging up
    if (k == 1 && i == 0 && j == 0) s.position[p].z -= 0.90 * mm;  // not on the face
  }
  const DamageMetrics m = measure_damage(s, model);
  EXPECT_NEAR(m.crater.depth, 0.30 * mm, 1e-12);
  EXPECT_NEAR(m.crater.width_x, 4 * dp, 1e-12);  // x in [-1.5 dp, 1.5 dp]
  EXPECT_NEAR(m.crater.width_y, 4 * dp, 1e-12);
  const auto j = to_json(m)["damage"]["crater"];
  EXPECT_NEAR(j["depth_mm"].get<double>(), 0.30, 1e-9);
  EXPECT_NEAR(j["width_mm"].get<double>(), 0.64, 1e-9);

  // A sink under dp / 10 is no crater: its depth is reported, its width is 0.
  Model shallow = small_model("quarter");
  for (std::size_t p = 0; p < shallow.store.owned(); ++p)
    if (shallow.store.body[p] == 1 && layer(shallow.store.initial_position[p]) == top_layer)
      shallow.store.position[p].z -= 0.05 * dp;
  const DamageMetrics n = measure_damage(shallow.store, shallow);
  EXPECT_NEAR(n.crater.depth, 0.05 * dp, 1e-12);
  EXPECT_EQ(n.crater.width_x, 0.0);
  EXPECT_EQ(n.crater.width_y, 0.0);
}

TEST(DamageMetricsTest, ProjectileVelocityPenetrationAndPerforation) {
  Model model = small_model("quarter");
  ParticleStore& s = model.store;
  DamageMetrics m = measure_damage(s, model);
  EXPECT_NEAR(m.projectile.residual_velocity, 600.0, 1e-9);
  EXPECT_NEAR(m.projectile.penetration_depth, 0.0, 1e-15);  // touching the face, gap 0
  EXPECT_FALSE(m.projectile.perforated);

  // Sunk 1 mm: the lowest point is 1 mm below the face; still in the plate.
  for (std::size_t p = 0; p < s.owned(); ++p)
    if (s.body[p] == 0) s.position[p].z -= 1.0 * mm;
  m = measure_damage(s, model);
  EXPECT_NEAR(m.projectile.penetration_depth, 1.0 * mm, 1e-12);
  EXPECT_FALSE(m.projectile.perforated);

  // 2.5 mm further: the centroid (0.75 mm above the lowest point) is below the
  // bottom face at -1.6 mm. Half of the particles (by index) twice as heavy at
  // 300 m/s, the rest at 100 m/s upwards.
  double mass = 0.0, momentum = 0.0;
  for (std::size_t p = 0; p < s.owned(); ++p) {
    if (s.body[p] != 0) continue;
    s.position[p].z -= 2.5 * mm;
    if (p % 2) {
      s.mass[p] *= 2.0;
      s.velocity[p].z = -300.0;
    } else {
      s.velocity[p].z = 100.0;
    }
    mass += s.mass[p];
    momentum += -s.mass[p] * s.velocity[p].z;
  }
  m = measure_damage(s, model);
  EXPECT_NEAR(m.projectile.residual_velocity, momentum / mass, 1e-9);
  EXPECT_GT(m.projectile.residual_velocity, 100.0);
  EXPECT_NEAR(m.projectile.penetration_depth, 3.5 * mm, 1e-12);
  EXPECT_TRUE(m.projectile.perforated);

  // Rebounding: a negative residual velocity.
  for (std::size_t p = 0; p < s.owned(); ++p)
    if (s.body[p] == 0) s.velocity[p].z = 50.0;
  EXPECT_NEAR(measure_damage(s, model).projectile.residual_velocity, -50.0, 1e-9);

  const auto j = to_json(m)["projectile_extra"];
  EXPECT_TRUE(j["perforated"].get<bool>());
  EXPECT_NEAR(j["penetration_depth_mm"].get<double>(), 3.5, 1e-9);
}

TEST(DamageMetricsTest, PlainTargetHasNoPliesOrInterfacesButFaces) {
  Model model = small_model("quarter", plain_case);
  ASSERT_FALSE(model.laminate.has_value());
  mark(model, [](long i, long j, int k) -> std::uint8_t {
    return k == bottom_layer && j == 0 && i < 3 ? fiber_tension | matrix_cracking : 0;
  });
  const DamageMetrics m = measure_damage(model.store, model);
  EXPECT_TRUE(m.per_ply.empty());
  EXPECT_TRUE(m.interfaces.empty());
  EXPECT_EQ(m.back_face.fiber_broken, 12u);
  EXPECT_EQ(m.back_face.matrix_cracks, 1u);
  EXPECT_NEAR(m.back_face.matrix_extent_x, 6 * dp, 1e-12);
  const auto j = to_json(m)["damage"];
  EXPECT_TRUE(j["counts_per_ply"].is_array());
  EXPECT_TRUE(j["counts_per_ply"].empty());
  EXPECT_TRUE(j["interfaces"].is_array());
  EXPECT_TRUE(j["interfaces"].empty());
}

std::vector<std::string> keys(const nlohmann::ordered_json& j) {
  std::vector<std::string> out;
  for (const auto& item : j.items()) out.push_back(item.key());
  return out;
}

TEST(DamageMetricsTest, JsonKeysAreTheDocumentedOnes) {
  Model model = small_model("quarter");
  mark(model, symmetric_pattern);
  const nlohmann::ordered_json j = to_json(measure_damage(model.store, model));
  using Keys = std::vector<std::string>;
  const Keys modes{"fiber_tension", "fiber_compression", "matrix_cracking", "matrix_crushing",
                   "delamination"};
  EXPECT_EQ(keys(j), (Keys{"damage", "projectile_extra"}));
  const auto& d = j["damage"];
  EXPECT_EQ(keys(d),
            (Keys{"counts", "counts_per_ply", "interfaces", "front_face", "back_face", "crater",
                  "sections"}));
  EXPECT_EQ(keys(d["counts"]), modes);
  Keys ply{"ply", "angle"};
  ply.insert(ply.end(), modes.begin(), modes.end());
  EXPECT_EQ(keys(d["counts_per_ply"][0]), ply);
  EXPECT_EQ(d["counts_per_ply"][15]["ply"].get<int>(), 15);
  EXPECT_EQ(d["counts"]["delamination"].get<std::size_t>(), 4u * 18u);
  EXPECT_EQ(keys(d["interfaces"][0]),
            (Keys{"name", "z_mm", "area_mm2", "extent_x_mm", "extent_y_mm", "particles"}));
  EXPECT_EQ(d["interfaces"][0]["name"].get<std::string>(), "0/90");
  for (const char* face : {"front_face", "back_face"})
    EXPECT_EQ(keys(d[face]),
              (Keys{"matrix_extent_x_mm", "matrix_extent_y_mm", "fiber_broken", "matrix_cracks"}));
  EXPECT_EQ(keys(d["crater"]), (Keys{"depth_mm", "width_mm", "width_y_mm"}));
  EXPECT_EQ(keys(j["projectile_extra"]),
            (Keys{"residual_velocity", "penetration_depth_mm", "perforated"}));
  // The pattern's back-face cracking: x in +-[2.5 dp, 3.5 dp], |y| < 3 dp, two
  // bands, one on each side of x = 0.
  EXPECT_EQ(d["back_face"]["matrix_cracks"].get<std::size_t>(), 2u);
  EXPECT_NEAR(d["back_face"]["matrix_extent_x_mm"].get<double>(), 8 * 0.16, 1e-9);
  EXPECT_NEAR(d["back_face"]["matrix_extent_y_mm"].get<double>(), 6 * 0.16, 1e-9);
}

}  // namespace
}  // namespace lamina
