// Checks of the whole case (setup/case_checks): each refusal names the key and
// says what to change, runs before the model is allocated, and applies to
// `lamina check`, `run` and `sweep` alike. Where a check rests on a claim about
// the built model (where the ball starts, how many particles there are, which
// particles are held), the claim is tested against the model itself.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "lamina/core/error.hpp"
#include "lamina/geometry/builders.hpp"
#include "lamina/setup/case_checks.hpp"
#include "lamina/setup/case_reader.hpp"
#include "lamina/setup/model.hpp"
#include "lamina/solver/solver.hpp"

namespace lamina {
namespace {

namespace fs = std::filesystem;

std::string file_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

const std::string minimal = file_text(std::string(LAMINA_TEST_DATA) + "/cases/minimal.toml");
const std::string laminate =
    file_text(std::string(LAMINA_SOURCE_DIR) + "/cases/paper-coarse-600.toml");

/// The message of the InputError that reading throws, or "(no error)".
std::string error_of(const std::string& text, const std::vector<std::string>& sets = {}) {
  try {
    parse_case(text, "case.toml", sets);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

#define EXPECT_CONTAINS(haystack, needle) \
  EXPECT_NE(std::string(haystack).find(needle), std::string::npos) << (haystack)

// --- the projectile's start ------------------------------------------------

TEST(CaseValidationTest, BallStartsGapPlusSpacingAboveThePlate) {
  // The contact check rests on this: the closest ball-plate pair at t = 0 is
  // gap + spacing apart, for every symmetry.
  for (Symmetry sym : {Symmetry::quarter, Symmetry::half, Symmetry::full}) {
    for (double gap : {0.0, 0.03e-3}) {
      const double dp = 0.25e-3;
      const auto ball = sphere_lattice(1.5e-3, dp, gap, sym);
      const auto plate = plate_lattice({6e-3, 6e-3, 1e-3}, dp, sym);
      double closest = std::numeric_limits<double>::infinity();
      for (const auto& b : ball)
        for (const auto& p : plate) closest = std::min(closest, norm(b - p));
      EXPECT_NEAR(closest, gap + dp, 1e-15) << to_string(sym) << " gap " << gap;
    }
  }
}

TEST(CaseValidationTest, OnAxisLatticePutsAColumnOnTheImpactLineOfAFullModel) {
  // model.lattice_on_axis: odd counts across the plate, one particle column
  // on x = 0 and a row on y = 0 (plate and ball), the lattice still symmetric
  // about both planes; the ball still starts gap + spacing above the plate.
  const double dp = 0.25e-3;
  const auto plate = plate_lattice({6e-3, 6e-3, 1e-3}, dp, Symmetry::full, true);
  const auto ball = sphere_lattice(1.5e-3, dp, 0.0, Symmetry::full, true);
  auto on_axis = [](const std::vector<Vec3>& points) {
    std::size_t n = 0;
    for (const auto& p : points) n += (p.x == 0.0 && p.y == 0.0);
    return n;
  };
  EXPECT_EQ(on_axis(plate), 4u);  // the 4 layers of 1 mm at 0.25 mm
  EXPECT_GT(on_axis(ball), 0u);
  EXPECT_EQ(plate.size(), 25u * 25u * 4u);  // 6 mm / 0.25 mm = 24, made odd
  double sx = 0.0, sy = 0.0;
  for (const auto& p : plate) sx += p.x, sy += p.y;
  EXPECT_NEAR(sx, 0.0, 1e-15);
  EXPECT_NEAR(sy, 0.0, 1e-15);
  double closest = std::numeric_limits<double>::infinity();
  for (const auto& b : ball)
    for (const auto& p : plate) closest = std::min(closest, norm(b - p));
  EXPECT_NEAR(closest, dp, 1e-15);
  // The default straddles the planes: nothing on them.
  EXPECT_EQ(on_axis(plate_lattice({6e-3, 6e-3, 1e-3}, dp, Symmetry::full)), 0u);
}

TEST(CaseValidationTest, OnAxisLatticeIsRefusedWithMirrorPlanes) {
  for (const char* sym : {"quarter", "half"}) {
    const std::string e =
        error_of(minimal, {std::string("model.symmetry=") + sym, "model.lattice_on_axis=true"});
    EXPECT_CONTAINS(e, "case.toml: model.lattice_on_axis: true needs model.symmetry = \"full\"");
    EXPECT_CONTAINS(e, "straddle them at half a spacing");
  }
  EXPECT_EQ(error_of(minimal,
                     {"model.symmetry=full", "model.spacing=0.3 mm", "model.lattice_on_axis=true"}),
            "(no error)");
  EXPECT_CONTAINS(error_of(minimal, {"model.lattice_on_axis=1"}), "model.lattice_on_axis");
}

TEST(CaseValidationTest, BallWithinContactDistanceAtStartIsRefused) {
  // d0 = 1.5 x 0.25 mm = 0.375 mm, the closest pair 0.25 mm apart.
  const std::string e = error_of(minimal, {"contact.distance_ratio=1.5"});
  EXPECT_CONTAINS(e, "case.toml: projectile.gap: ");
  EXPECT_CONTAINS(e, "closer than the contact distance d0");
  EXPECT_CONTAINS(e, "set projectile.gap to at least 125 um");
  EXPECT_CONTAINS(e, "contact.distance_ratio to at most 1");
  // The gap it advises is accepted, a hair less is not.
  EXPECT_EQ(error_of(minimal, {"contact.distance_ratio=1.5", "projectile.gap=0.125 mm",
                               "run.end_time=2 us"}),
            "(no error)");
  EXPECT_CONTAINS(error_of(minimal, {"contact.distance_ratio=1.5", "projectile.gap=0.124 mm",
                                     "run.end_time=2 us"}),
                  "projectile.gap: at t = 0");
  // Touching at d0 exactly (the default) pushes nothing and is accepted.
  EXPECT_EQ(error_of(minimal), "(no error)");
}

TEST(CaseValidationTest, NegativeGapIsRefused) {
  const std::string e = error_of(minimal, {"projectile.gap=-0.1 mm"});
  EXPECT_CONTAINS(e, "case.toml: projectile.gap: -100 um is negative");
  EXPECT_CONTAINS(e, "inside the plate");
  EXPECT_CONTAINS(e, "set gap >= 0");
  EXPECT_CONTAINS(e, "(from --set projectile.gap=-0.1 mm)");
}

TEST(CaseValidationTest, RunThatEndsBeforeContactIsRefused) {
  // 1 mm at 100 m/s is 10 us of flight; the case ends at 0.5 us.
  const std::string e = error_of(minimal, {"projectile.gap=1 mm"});
  EXPECT_CONTAINS(e, "case.toml: run.end_time: 500 ns ends before the ball reaches the plate");
  EXPECT_CONTAINS(e, "takes 10 us");
  EXPECT_EQ(error_of(minimal, {"projectile.gap=1 mm", "run.end_time=12 us"}), "(no error)");
}

TEST(CaseValidationTest, EndTimeMustBePositive) {
  EXPECT_CONTAINS(error_of(minimal, {"run.end_time=0"}),
                  "case.toml: run.end_time: 0 is out of range; expected end_time > 0");
  EXPECT_CONTAINS(error_of(minimal, {"run.end_time=-1 us"}), "expected end_time > 0");
  EXPECT_CONTAINS(error_of(minimal, {"run.output_interval=0"}), "expected output_interval > 0");
}

// --- the laminate ----------------------------------------------------------

TEST(CaseValidationTest, OffAxisPliesNeedTheFullModel) {
  const std::string text = [] {
    std::string t = laminate;
    t.replace(t.find("\"[0_4/90_4]s\""), 13, "\"[45/0/-45/90]s\"");
    t.replace(t.find("\"1.6 mm\"]"), 9, "\"0.8 mm\"]");
    return t;
  }();
  for (const char* symmetry : {"quarter", "half"}) {
    const std::string e = error_of(text, {std::string("model.symmetry=") + symmetry});
    EXPECT_CONTAINS(e, std::string("case.toml: model.symmetry: \"") + symmetry +
                           "\" needs every ply at 0 or 90 degrees");
    EXPECT_CONTAINS(e, "45/0/-45/90/90/-45/0/45");
    EXPECT_CONTAINS(e, "set model.symmetry = \"full\"");
    EXPECT_CONTAINS(e, "cross-ply");
  }
  // The full model of the same lay-up is accepted (at a spacing its 1-ply
  // blocks can hold), and so is a cross-ply in a quarter model.
  EXPECT_EQ(error_of(text, {"model.symmetry=full", "model.spacing=0.03 mm",
                            "target.size=[\"4 mm\", \"4 mm\", \"0.8 mm\"]"}),
            "(no error)");
  EXPECT_EQ(error_of(laminate), "(no error)");
}

TEST(CaseValidationTest, PliesTooThinForTheSpacingAreRefusedWithTheSpacingNeeded) {
  // Interlayers at every interface make each 0.1 mm ply a block of its own;
  // at 0.16 mm two interfaces fall on one particle layer.
  const std::string e = error_of(laminate, {"laminate.interlayers=every_interface"});
  EXPECT_CONTAINS(
      e, "case.toml: model.spacing: a spacing of 0.16 mm is too coarse for plies of 0.1 mm");
  EXPECT_CONTAINS(e, "(from --set laminate.interlayers=every_interface)");
  EXPECT_CONTAINS(e, "make the spacing finer (at most 0.0333 mm");
  // The advised spacing works.
  EXPECT_EQ(error_of(laminate, {"laminate.interlayers=every_interface", "model.spacing=0.0333 mm",
                                "target.size=[\"2 mm\", \"2 mm\", \"1.6 mm\"]"}),
            "(no error)");
  // [0/90]2s: single-ply blocks between angles, too.
  std::string alternating = laminate;
  alternating.replace(alternating.find("\"[0_4/90_4]s\""), 13, "\"[0/90]2s\"");
  alternating.replace(alternating.find("\"1.6 mm\"]"), 9, "\"0.8 mm\"]");
  EXPECT_CONTAINS(error_of(alternating), "too coarse for plies of 0.1 mm");
  // Plies thinner than the spacing are fine where the blocks between
  // interlayers are thick enough: the paper's coarse model is 0.1 mm plies at
  // 0.16 mm in blocks of 4 and 8 plies (its thickness adjustments are warnings).
  EXPECT_EQ(error_of(laminate), "(no error)");
}

TEST(CaseValidationTest, DeeplyNestedLayupIsRefused) {
  // The lay-up parser recurses per group; 100,000 nested groups overflowed
  // the stack (found by fuzz/). 16 levels are read, 17 refused.
  const auto nested = [](int levels) {
    return std::string(static_cast<std::size_t>(levels), '(') + "0" +
           std::string(static_cast<std::size_t>(levels), ')') + "_16";
  };
  EXPECT_EQ(error_of(laminate, {"laminate.layup=" + nested(16)}), "(no error)");  // 16 plies at 0
  const std::string e = error_of(laminate, {"laminate.layup=" + nested(17)});
  EXPECT_CONTAINS(e, "case.toml: laminate.layup: ");
  EXPECT_CONTAINS(e, "groups nested more than 16 deep");
  EXPECT_CONTAINS(error_of(laminate, {"laminate.layup=" + nested(100000)}), "nested more than 16");
}

TEST(CaseValidationTest, LaminateThicknessMustMatchThePlies) {
  const std::string e = error_of(laminate, {"target.size=[\"18 mm\", \"18 mm\", \"2 mm\"]"});
  EXPECT_CONTAINS(e, "case.toml: target.size[2]: 2 mm is not the laminate's thickness");
  EXPECT_CONTAINS(e, "16 plies of laminate.ply_thickness 100 um make 1.6 mm");
  EXPECT_CONTAINS(e, "set target.size[2] to \"1.6 mm\"");
}

TEST(CaseValidationTest, LaminateNeedsOrthotropicMaterials) {
  const std::string e = error_of(laminate, {"laminate.ply_material=steel"});
  EXPECT_CONTAINS(e, "case.toml: laminate.ply_material: \"steel\" is an isotropic EOS material");
  EXPECT_CONTAINS(e, "model = \"orthotropic\"");
}

// --- the model's size ------------------------------------------------------

TEST(CaseValidationTest, SizeEstimateMatchesTheBuiltModel) {
  struct Variant {
    std::string text;
    std::vector<std::string> sets;
  };
  const std::vector<Variant> variants = {
      {minimal, {}},
      {minimal, {"model.symmetry=half"}},
      {minimal, {"model.symmetry=full", "model.spacing=0.3 mm"}},
      {minimal, {"model.symmetry=full", "model.spacing=0.3 mm", "model.lattice_on_axis=true"}},
      {minimal,
       {"model.symmetry=full", "model.lattice_on_axis=true", "projectile.diameter=1.37 mm",
        "model.spacing=0.11 mm"}},
      {minimal, {"projectile.diameter=1.37 mm", "model.spacing=0.11 mm"}},
      {minimal, {"target.size=[\"5.1 mm\", \"4.3 mm\", \"0.7 mm\"]"}},
      {laminate, {}},
  };
  for (const auto& v : variants) {
    const Case c = parse_case(v.text, "case.toml", v.sets);
    const Model m = build_model(c);
    const ModelSizeEstimate e = estimate_model_size(c);
    EXPECT_EQ(e.projectile, static_cast<double>(m.bodies[0].particles)) << v.sets.size();
    EXPECT_EQ(e.target, static_cast<double>(m.bodies[1].particles)) << v.sets.size();
  }
}

TEST(CaseValidationTest, BytesPerParticleCoverWhatTheStoreAndListsHold) {
  // The estimate must not fall below what `lamina check` counts (the store
  // and the neighbour lists); the rest of its margin is the measured peak
  // (case_checks.hpp). A store grown by new fields shows up here.
  for (const char* ratio : {"1.2", "2"}) {
    const Case c =
        parse_case(minimal, "case.toml", {std::string("model.smoothing_ratio=") + ratio});
    Model m = build_model(c);
    Solver solver(m.setup, m.store);
    const auto& lists = solver.neighbours();
    const double list_bytes =
        static_cast<double>((lists.body.index.capacity() + lists.contact.index.capacity() +
                             lists.body.offset.capacity() + lists.contact.offset.capacity()) *
                            sizeof(std::uint32_t));
    const double counted = (static_cast<double>(solver.particles().bytes()) + list_bytes) /
                           static_cast<double>(solver.particles().owned());
    const ModelSizeEstimate e = estimate_model_size(c);
    EXPECT_GE(e.neighbours, lists.body.mean_neighbours()) << ratio;
    EXPECT_GE(e.bytes_per_particle, counted) << ratio;
    EXPECT_LT(e.bytes_per_particle, 5.0 * counted) << ratio;  // and not absurdly above it
  }
}

TEST(CaseValidationTest, ModelBeyondTheMemoryIsRefusedWithWhatIsNeededAndWhatThereIs) {
  const Case c = parse_case(minimal, "case.toml", {"model.spacing=0.018 mm"});
  const ModelSizeEstimate e = estimate_model_size(c);
  ASSERT_GT(e.bytes(), 2e9);
  ASSERT_LT(e.bytes(), 5e9);
  const AvailableMemory budget{1.5e9, "a test's figure"};
  std::string advised;
  try {
    check_case(c, {.memory = budget, .origin = {}});
    FAIL() << "no error";
  } catch (const InputError& error) {
    const std::string m = error.what();
    EXPECT_CONTAINS(m, "case.toml: model.spacing: the model needs ");
    EXPECT_CONTAINS(m, fmt::format("{:.0f} particles", e.total()));
    EXPECT_CONTAINS(m, fmt::format("about {:.4g} GB of memory", e.bytes() / 1e9));
    EXPECT_CONTAINS(m, "but this machine has 1.5 GB available (a test's figure)");
    const auto at = m.find("at least ") + 9;
    advised = m.substr(at, m.find(',', at) - at);
  }
  // The advised spacing fits.
  const Case coarser = parse_case(minimal, "case.toml", {"model.spacing=" + advised});
  EXPECT_LE(estimate_model_size(coarser).bytes(), 1.5e9);
  EXPECT_NO_THROW(check_case(coarser, {.memory = budget, .origin = {}}));
}

TEST(CaseValidationTest, HugeModelIsRefusedBeforeAnythingIsAllocated) {
  // 2.5e21 particles: had anything been allocated for them, this would be
  // std::bad_alloc or a crash, not an InputError, and it would not be quick.
  const auto t0 = std::chrono::steady_clock::now();
  const std::string e =
      error_of(minimal, {"target.size=[\"100 m\", \"100 m\", \"1 m\"]", "model.spacing=1 um"});
  EXPECT_CONTAINS(e, "case.toml: model.spacing: the model needs 2.5e+21 particles");
  EXPECT_CONTAINS(e, "make model.spacing at least");
  Case in_code = parse_case(minimal, "case.toml");
  in_code.target.size = {100.0, 100.0, 1.0};
  in_code.model.spacing = 1e-6;
  EXPECT_THROW(build_model(in_code), InputError);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
}

TEST(CaseValidationTest, NeighbourListsBeyond32BitsAreRefused) {
  // 1e8 particles x 80 neighbours: past 2^32 list entries even with memory to spare.
  Case c = parse_case(minimal, "case.toml");
  c.target.size = {0.6, 0.6, 20e-3};
  ASSERT_GT(estimate_model_size(c).total(), 5.4e7);
  try {
    check_case(c, {.memory = AvailableMemory{1e18, "plenty"}, .origin = {}});
    FAIL() << "no error";
  } catch (const InputError& error) {
    EXPECT_CONTAINS(error.what(), "case.toml: model.spacing: ");
    EXPECT_CONTAINS(error.what(), "that the 32-bit lists can index");
    EXPECT_CONTAINS(error.what(), "make model.spacing at least");
  }
}

TEST(CaseValidationTest, MachineMemoryIsRead) {
  const auto m = available_memory();
#ifdef __linux__
  ASSERT_TRUE(m.has_value());
  EXPECT_GT(m->bytes, 1e6);
  EXPECT_FALSE(m->source.empty());
#endif
}

TEST(CaseValidationTest, BallWithoutParticlesIsRefused) {
  const std::string e = error_of(minimal, {"projectile.diameter=0.2 mm"});
  EXPECT_CONTAINS(e, "case.toml: projectile.diameter: 200 um holds no particle at model.spacing");
  EXPECT_CONTAINS(e, "make the spacing smaller than the diameter");
  // A 0.44 mm ball holds the lattice point (0.125, 0.125, 0.125) mm, 0.217 mm out.
  EXPECT_EQ(error_of(minimal, {"projectile.diameter=0.44 mm"}), "(no error)");
}

TEST(CaseValidationTest, HeldEdgesThatHoldTheWholePlateAreRefused) {
  // The 6 mm plate at 0.25 mm: the innermost particles are 2.875 mm from the edges.
  const std::string e = error_of(minimal, {"target.fixed_edge_width=2.9 mm"});
  EXPECT_CONTAINS(e, "case.toml: target.fixed_edge_width: 2.9 mm holds every particle");
  EXPECT_CONTAINS(e, "no particle is more than 2.875 mm from a lateral edge");
  EXPECT_CONTAINS(e, "make it smaller than 2.87 mm");
  // Just inside the limit, the built model has free particles left; that is
  // the claim the check rests on.
  const Model m =
      build_model(parse_case(minimal, "case.toml", {"target.fixed_edge_width=2.87 mm"}));
  EXPECT_GT(m.bodies[1].held, 0u);
  EXPECT_LT(m.bodies[1].held, m.bodies[1].particles);
}

// --- every command refuses the same cases ----------------------------------

int exit_code_of(const std::string& args, std::string& output) {
  const std::string command = std::string(LAMINA_BINARY) + " " + args + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return -1;
  std::array<char, 4096> buffer{};
  while (std::fgets(buffer.data(), buffer.size(), pipe)) output += buffer.data();
  const int status = pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(CaseValidationTest, CheckRunAndSweepRefuseAlikeAndWriteNothing) {
  const fs::path dir =
      fs::temp_directory_path() / ("lamina_validation_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const std::string file = std::string(LAMINA_TEST_DATA) + "/cases/minimal.toml";
  const std::string set = " --set contact.distance_ratio=1.5";
  for (const std::string& command :
       {"check " + file + set, "run " + file + set + " --quiet --out " + (dir / "run").string(),
        "sweep " + file + set + " --quiet --velocities 50,100 --out " + (dir / "sweep").string()}) {
    std::string output;
    EXPECT_EQ(exit_code_of(command, output), 2) << command << "\n" << output;
    EXPECT_CONTAINS(output, "minimal.toml: projectile.gap: ");
    EXPECT_CONTAINS(output, "(from --set contact.distance_ratio=1.5)");
  }
  EXPECT_FALSE(fs::exists(dir / "run"));  // refused before the output folder is made
  fs::remove_all(dir);
}

}  // namespace
}  // namespace lamina
