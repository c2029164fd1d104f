// The particle field registry (particles/store.hpp, particle_field_table):
// what add() and the ghosts do with each field, every saved field through a
// checkpoint file and back, the ghost copies against their mirrored sources,
// and a frame's arrays against the fields the registry puts in frames.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

#include "lamina/damage/chang_chang.hpp"
#include "lamina/particles/store.hpp"
#include "lamina/run/checkpoint.hpp"
#include "lamina/run/particle_frames.hpp"
#include "lamina/setup/case_reader.hpp"
#include "lamina/setup/case_writer.hpp"
#include "lamina/setup/library.hpp"
#include "lamina/setup/model.hpp"
#include "lamina/solver/solver.hpp"

#include "temp_dir.hpp"

namespace lamina {
namespace {

namespace fs = std::filesystem;

// A 4 x 4 mm quarter of the paper's laminate at the coarse spacing: two
// mirror planes, plies, interlayers, damage; the kernel average and the
// strain-rate energy form, matrix cracks that open, and a Johnson-Cook
// copper ball (the plastic state), so that every working array is in use.
Case laminate_case(bool plastic_ball = true) {
  std::vector<std::string> overrides = {"target.size=[0.004, 0.004, 0.0016]",
                                        "laminate.failure_stress=kernel_average",
                                        "sph.energy=strain_rate", "laminate.nonlinear_shear=true",
                                        "laminate.matrix_cracks_open=true"};
  if (plastic_ball) overrides.emplace_back("projectile.material=\"ofhc_copper\"");
  return read_case(std::string(LAMINA_SOURCE_DIR) + "/cases/paper-coarse-600.toml", overrides);
}

template <class Field>
using value_of = typename std::decay_t<Field>::value_type;

// The raw bytes of the first `n` values of a field.
template <class Field>
std::string owned_bytes(const ParticleStore& s, const Field& f, std::size_t n) {
  const auto& values = s.*f.member;
  return {reinterpret_cast<const char*>(values.data()), n * sizeof(values[0])};
}

TEST(FieldRegistry, AddGivesEveryFieldItsInitialValueAndGhostsOnlyTheHotOnes) {
  ParticleStore s;
  s.add({1.0, 2.0, 3.0}, {4.0, 5.0, 6.0}, 7.0, 8.0, 9.0, 10.0, 2, 1);
  s.add({-1.0, 2.0, 3.0}, {4.0, 5.0, 6.0}, 7.0, 8.0, 9.0, 10.0, 0, 0);
  // The arguments of add() and the particle number are set; every other
  // added field holds the table's initial value.
  const std::set<std::string_view> given = {"position",  "velocity",        "mass",     "density",
                                            "smoothing", "spacing",         "material", "body",
                                            "id",        "initial_position"};
  for_each_particle_field([&](const auto& f) {
    const auto& values = s.*f.member;
    if (!f.added()) {
      EXPECT_TRUE(values.empty()) << f.name << ": sized by its user, not by add()";
      return;
    }
    ASSERT_EQ(values.size(), 2u) << f.name;
    if (given.count(f.name)) return;
    for (const auto& v : values) EXPECT_EQ(std::memcmp(&v, &f.initial, sizeof v), 0) << f.name;
  });
  EXPECT_EQ(s.material[0], 2);
  EXPECT_EQ(s.body[0], 1);
  EXPECT_EQ(s.id[1], 1u);
  EXPECT_EQ(s.initial_position[1].x, -1.0);
  EXPECT_EQ(s.ply[0], -1);
  EXPECT_EQ(s.material_axes[0].m[1][1], 1.0);
  EXPECT_EQ(s.damage_time[0][4], -1.0f);

  const GhostLink link{.source = 1, .planes = 1};
  s.add_ghosts(&link, 1, {MirrorPlane{.axis = 0, .offset = 0.5}});
  for_each_particle_field([&](const auto& f) {
    const std::size_t expected = f.has_ghosts() ? 3u : (f.added() ? 2u : 0u);
    EXPECT_EQ((s.*f.member).size(), expected) << f.name;
  });
  ASSERT_EQ(s.ghost_runs().size(), 1u);
  EXPECT_EQ(s.ghost_runs()[0].kind, GhostSource::mirror);
  EXPECT_EQ(s.ghost_runs()[0].count, 1u);
  s.clear_ghosts();
  for_each_particle_field(
      [&](const auto& f) { EXPECT_EQ((s.*f.member).size(), f.added() ? 2u : 0u) << f.name; });
  EXPECT_TRUE(s.ghost_runs().empty());
}

TEST(FieldRegistry, BytesCountEveryField) {
  ParticleStore s;
  s.add({}, {}, 1.0, 1.0, 1.0, 1.0, 0, 0);
  s.half_velocity.resize(1000);  // a working array counts as the others do
  std::size_t sum = 0;
  for_each_particle_field([&](const auto& f) {
    const auto& v = s.*f.member;
    sum += v.capacity() * sizeof(v[0]);
  });
  EXPECT_GE(s.bytes(), sum);
  EXPECT_GE(sum, 1000 * sizeof(Vec3));
}

// The reflection R = diag(+-1) of the planes a ghost mirrors across, as a
// matrix, so that the test maps vectors and tensors apart from MirrorImage.
Mat3 reflection(const std::vector<MirrorPlane>& planes, std::uint32_t bits) {
  Mat3 r = Mat3::identity();
  for (std::size_t p = 0; p < planes.size(); ++p)
    if (bits & (1u << p)) {
      const auto a = static_cast<std::size_t>(planes[p].axis);
      r.m[a][a] = -r.m[a][a];
    }
  return r;
}

// Every ghost-copied field of every ghost equals its source's value mirrored:
// a point across the planes, a vector as R v, a tensor as R s R, a scalar as it is.
TEST(FieldRegistry, GhostCopiedFieldsAreTheirSourcesMirrored) {
  const Model model = build_model(laminate_case());
  Solver solver(model.setup, model.store);
  ParticleStore& s = solver.particles();
  const auto& planes = solver.setup().planes;
  ASSERT_EQ(planes.size(), 2u);
  ASSERT_GT(s.ghosts(), 0u);
  // Values with no symmetry of their own, so that a wrong sign shows.
  for (std::size_t i = 0; i < s.owned(); ++i) {
    const double k = 1.0 + static_cast<double>(i % 17);
    s.velocity[i] = {1.0 * k, -2.0 * k, 3.0 * k};
    s.wave_axis[i] = {-4.0 * k, 5.0 * k, 6.0 * k};
    s.stress[i] = Sym3{1.0 * k, 2.0 * k, 3.0 * k, 4.0 * k, 5.0 * k, 6.0 * k};
    s.artificial_stress[i] = Sym3{-1.0 * k, 2.0 * k, -3.0 * k, 4.0 * k, -5.0 * k, 6.0 * k};
    s.pressure[i] = 7.0 * k;
    s.sound_speed[i] = 8.0 * k;
  }
  s.refresh_ghosts(planes);
  bool both_planes = false;
  const std::size_t n = s.owned();
  for (std::size_t g = n; g < s.size(); ++g) {
    const GhostLink link = s.ghost_link[g - n];
    both_planes = both_planes || link.planes == 3u;
    const Mat3 r = reflection(planes, link.planes);
    for_each_particle_field([&](const auto& f) {
      using T = value_of<decltype(f)>;
      if (!f.refreshed()) return;
      const auto& v = s.*f.member;
      const T& source = v[link.source];
      const T& ghost = v[g];
      if constexpr (std::is_same_v<T, Vec3>) {
        Vec3 expected = r * source;
        if (f.flags.ghost == GhostCopy::point)
          for (std::size_t p = 0; p < planes.size(); ++p)
            if (link.planes & (1u << p)) {
              const int a = planes[p].axis;
              expected[a] = 2.0 * planes[p].offset + expected[a];  // r already negated it
            }
        for (int a = 0; a < 3; ++a) ASSERT_EQ(ghost[a], expected[a]) << f.name << " ghost " << g;
      } else if constexpr (std::is_same_v<T, Sym3>) {
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b)
            ASSERT_EQ(ghost(a, b), r.m[a][a] * source(a, b) * r.m[b][b])
                << f.name << " ghost " << g << " (" << a << ", " << b << ")";
      } else {
        ASSERT_EQ(std::memcmp(&ghost, &source, sizeof(T)), 0) << f.name << " ghost " << g;
      }
    });
  }
  EXPECT_TRUE(both_planes) << "the quarter model has ghosts across both planes";

  // An array filled on the owned particles takes the same mirror.
  std::vector<Sym3> trial(s.owned());
  for (std::size_t i = 0; i < n; ++i) trial[i] = s.stress[i];
  s.copy_to_ghosts(trial, planes);
  ASSERT_EQ(trial.size(), s.size());
  for (std::size_t g = n; g < s.size(); ++g)
    ASSERT_EQ(std::memcmp(&trial[g], &s.stress[g], sizeof(Sym3)), 0) << g;
}

// Every field the registry saves goes through a checkpoint file and back as
// it was, each byte, and comes back into a solver of the same model.
TEST(FieldRegistry, EverySavedFieldRoundTripsThroughACheckpoint) {
  const Case c = laminate_case();
  const Model model = build_model(c);
  Solver solver(model.setup, model.store);
  for (int k = 0; k < 3; ++k) solver.step();
  ParticleStore& s = solver.particles();
  const std::size_t n = s.owned();
  // A pattern in every saved field the model's own checks leave free (not
  // the particle numbers, materials and bodies that tie a state to its
  // model), distinct per field and particle, so that a field written in
  // another's place, or not at all, shows.
  unsigned char salt = 1;
  for_each_particle_field([&](const auto& f) {
    if (!f.saved()) return;
    ++salt;
    if (f.name == "id" || f.name == "material" || f.name == "body") return;
    auto& values = s.*f.member;
    ASSERT_GE(values.size(), n) << f.name;
    auto* bytes = reinterpret_cast<unsigned char*>(values.data());
    for (std::size_t b = 0; b < n * sizeof(values[0]); ++b)
      bytes[b] = static_cast<unsigned char>(b * 7 + salt);
  });
  const SolverState saved = solver.save_state();
  const fs::path path =
      checkpoint_path(lamina::testing::temp_dir("field_registry", "round_trip"), saved.steps);
  write_checkpoint(path, saved, RunProgress{}, write_case_toml(c, "test"), "lamina test");
  const Checkpoint back = read_checkpoint(path);
  std::size_t fields = 0;
  for_each_particle_field([&](const auto& f) {
    if (!f.saved()) return;
    ++fields;
    const std::string name = std::string(saved_group(f.flags.saved)) + "/" + std::string(f.name);
    const auto it = std::find_if(back.solver.arrays.begin(), back.solver.arrays.end(),
                                 [&](const StateArray& a) { return a.name == name; });
    ASSERT_NE(it, back.solver.arrays.end()) << name;
    using T = value_of<decltype(f)>;
    EXPECT_EQ(it->scalar, FieldElement<T>::scalar) << name;
    EXPECT_EQ(it->components, FieldElement<T>::components) << name;
    const std::string read(reinterpret_cast<const char*>(it->bytes.data()), it->bytes.size());
    EXPECT_TRUE(read == owned_bytes(s, f, n)) << name << " differs after the file";
  });
  EXPECT_EQ(back.solver.arrays.size(), fields) << "the file holds exactly the saved fields";

  // Into a solver of the same model: a state as a run saves it (no pattern).
  Solver first(model.setup, model.store);
  for (int k = 0; k < 3; ++k) first.step();
  Solver second(model.setup, model.store);
  second.restore_state(first.save_state());
  for_each_particle_field([&](const auto& f) {
    if (!f.saved()) return;
    EXPECT_TRUE(owned_bytes(first.particles(), f, n) == owned_bytes(second.particles(), f, n))
        << f.name << " differs after restore";
  });
}

// A frame holds, in the registry's frame places, exactly the fields it
// flags (whole or per damage mode), with their units, and the two arrays
// computed from them (displacement, von_mises) after their sources.
TEST(FieldRegistry, FramesHoldExactlyTheFieldsTheRegistryFlags) {
  const Model model = build_model(laminate_case());
  const Solver solver(model.setup, model.store);
  const std::vector<PointField> frame = particle_fields(solver.particles());
  std::vector<std::string> names;
  for (const auto& f : frame) names.push_back(f.name);

  std::vector<std::pair<int, std::string>> whole;
  std::vector<std::string> expected, units;
  for_each_particle_field([&](const auto& f) {
    if (f.in_frame() && f.flags.whole) whole.emplace_back(f.flags.frame_at, std::string(f.name));
  });
  std::sort(whole.begin(), whole.end());
  for (const auto& [at, name] : whole) {
    expected.push_back(name);
    if (name == "velocity") expected.emplace_back("displacement");
    if (name == "stress") expected.emplace_back("von_mises");
  }
  for (int mode = 0; mode < damage_mode_count; ++mode) {
    std::vector<std::pair<int, std::string>> per_mode;
    for_each_particle_field([&](const auto& f) {
      if (f.in_frame() && f.flags.per_mode)
        per_mode.emplace_back(f.flags.frame_at, std::string(f.frame_prefix()) + "_" +
                                                    std::string(damage_mode_name(mode)));
    });
    std::sort(per_mode.begin(), per_mode.end());
    for (const auto& [at, name] : per_mode) expected.push_back(name);
  }
  EXPECT_EQ(names, expected);

  // Each flagged field's unit and components as the registry has them.
  for_each_particle_field([&](const auto& f) {
    if (!f.in_frame() || !f.flags.whole) return;
    const auto it = std::find_if(frame.begin(), frame.end(),
                                 [&](const PointField& p) { return p.name == f.name; });
    ASSERT_NE(it, frame.end()) << f.name;
    EXPECT_EQ(it->unit, f.unit) << f.name;
    EXPECT_EQ(static_cast<std::size_t>(it->components),
              FieldElement<value_of<decltype(f)>>::components)
        << f.name;
  });
  // The frame's contract (docs/outputs.md) as it stands.
  EXPECT_EQ(names.front(), "id");
  EXPECT_EQ(names.size(), 18u + 2u + 3u * static_cast<std::size_t>(damage_mode_count));
}

// Without a plastic material the plastic state is not there at all: no
// memory, no checkpoint arrays, no frame arrays (the paper's runs are as
// they were before plastic models existed).
TEST(FieldRegistry, PlasticStateOnlyWhereAMaterialIsPlastic) {
  const Model model = build_model(laminate_case(false));
  const Solver solver(model.setup, model.store);
  const ParticleStore& s = solver.particles();
  EXPECT_TRUE(s.plastic_strain.empty());
  EXPECT_TRUE(s.temperature.empty());
  EXPECT_TRUE(s.jc_damage.empty());
  const SolverState state = solver.save_state();
  for (const StateArray& a : state.arrays) {
    EXPECT_EQ(a.name.find("plastic_strain"), std::string::npos);
    EXPECT_EQ(a.name.find("temperature"), std::string::npos);
    EXPECT_EQ(a.name.find("jc_damage"), std::string::npos);
  }
  const std::vector<PointField> frame = particle_fields(s);
  EXPECT_EQ(frame.size(), 15u + 2u + 3u * static_cast<std::size_t>(damage_mode_count));
  // With one: sized to the owned particles, the ball's at copper's T_ref.
  const Model plastic = build_model(laminate_case(true));
  const Solver with(plastic.setup, plastic.store);
  const ParticleStore& p = with.particles();
  ASSERT_EQ(p.temperature.size(), p.owned());
  EXPECT_EQ(p.plastic_strain.size(), p.owned());
  EXPECT_EQ(p.jc_damage.size(), p.owned());
  const double t_ref =
      std::get<JohnsonCook>(library_material("ofhc_copper")->strength).reference_temperature;
  std::size_t ball = 0;
  for (std::size_t i = 0; i < p.owned(); ++i) {
    const bool is_ball = p.body[i] == 0;
    ball += is_ball;
    EXPECT_EQ(p.temperature[i], is_ball ? t_ref : 0.0) << i;
  }
  EXPECT_GT(ball, 0u);
}

}  // namespace
}  // namespace lamina
