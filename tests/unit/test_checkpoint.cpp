// Checkpoints in process: the solver's state through an HDF5 file and back,
// bit for bit, and damaged files refused by name.
#include "lamina/run/checkpoint.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "lamina/core/error.hpp"
#include "lamina/setup/case_reader.hpp"
#include "lamina/setup/case_writer.hpp"
#include "lamina/setup/model.hpp"
#include "lamina/solver/solver.hpp"

#include "temp_dir.hpp"

namespace lamina {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir(const std::string& name) { return lamina::testing::temp_dir("checkpoint", name); }

// A 4 x 4 mm quarter of the paper's laminate at the coarse spacing (about
// 1500 particles): contact, plies, interlayers and damage in a few steps. The
// small skin makes the neighbour lists rebuild often, so that a saved state
// lies between rebuilds.
Case laminate_case() {
  return read_case(std::string(LAMINA_SOURCE_DIR) + "/cases/paper-coarse-600.toml",
                   {"target.size=[0.004, 0.004, 0.0016]", "model.skin_ratio=0.02"});
}

std::string bytes_of(const std::vector<std::byte>& b) {
  return {reinterpret_cast<const char*>(b.data()), b.size()};
}

const StateArray& array_named(const SolverState& s, const std::string& name) {
  for (const auto& a : s.arrays)
    if (a.name == name) return a;
  throw std::runtime_error("no array " + name);
}

// Every array byte for byte, and every counter.
void expect_same_state(const SolverState& a, const SolverState& b) {
  ASSERT_EQ(a.arrays.size(), b.arrays.size());
  EXPECT_EQ(a.particles, b.particles);
  for (const auto& x : a.arrays) {
    const StateArray& y = array_named(b, x.name);
    EXPECT_EQ(x.scalar, y.scalar) << x.name;
    EXPECT_EQ(x.components, y.components) << x.name;
    EXPECT_TRUE(x.bytes == y.bytes) << x.name << " differs";
  }
  EXPECT_EQ(std::memcmp(&a.time, &b.time, sizeof a.time), 0);
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(std::memcmp(&a.first_dt, &b.first_dt, sizeof a.first_dt), 0);
  EXPECT_EQ(std::memcmp(&a.damage_released, &b.damage_released, sizeof(double)), 0);
  EXPECT_EQ(a.rebuilds, b.rebuilds);
  EXPECT_EQ(a.fallbacks, b.fallbacks);
  EXPECT_EQ(std::memcmp(&a.contact.energy, &b.contact.energy, sizeof(double)), 0);
  EXPECT_EQ(
      std::memcmp(&a.contact.force_on_projectile, &b.contact.force_on_projectile, sizeof(Vec3)), 0);
  EXPECT_EQ(a.contact.active_pairs, b.contact.active_pairs);
}

template <class T>
bool same_owned(const std::vector<T>& a, const std::vector<T>& b, std::size_t n) {
  return std::memcmp(a.data(), b.data(), n * sizeof(T)) == 0;
}

RunProgress some_progress() {
  RunProgress p;
  p.next_output = 4e-7;
  p.frames = 3;
  p.next_map = 1;
  p.last_record_time = 3.5e-7;
  p.worst_energy_error = 0.004;
  p.initial_kinetic = 2.5;
  p.initial_total = 2.5;
  p.initial_momentum = {0.0, 0.0, -0.008};
  p.initial_projectile_velocity = -600.0;
  p.wall_seconds = 12.5;
  p.resumes = 2;
  p.map_files = {"maps/front_t0.40us.png", "maps/back_t0.40us.png"};
  return p;
}

// Save after `before` steps (and on to the next step between rebuilds),
// write, read back, restore into a new solver and go on 40 steps alongside;
// the state saved into `saved_out` where given.
void expect_round_trip(const Case& c, int before, const char* name,
                       SolverState* saved_out = nullptr) {
  const Model model = build_model(c);
  Solver a(model.setup, model.store);
  for (int k = 0; k < before; ++k) a.step();
  // Save between rebuilds: the positions then differ from those the ghosts
  // and lists were built at, which is what restore_state must reproduce.
  for (std::size_t before = a.neighbour_rebuilds() - 1; a.neighbour_rebuilds() != before;) {
    before = a.neighbour_rebuilds();
    a.step();
  }
  const SolverState saved = a.save_state();
  ASSERT_NE(bytes_of(array_named(saved, "solver/reference_position").bytes),
            bytes_of(array_named(saved, "particles/position").bytes));

  const fs::path dir = temp_dir(name);
  const fs::path file = checkpoint_path(dir, saved.steps);
  const std::string case_toml = write_case_toml(c, "test");
  write_checkpoint(file, saved, some_progress(), case_toml, "lamina test");
  const Checkpoint loaded = read_checkpoint(file);
  expect_same_state(saved, loaded.solver);
  EXPECT_EQ(loaded.case_toml, case_toml);
  EXPECT_EQ(loaded.version, "lamina test");
  EXPECT_EQ(loaded.run.map_files, some_progress().map_files);
  EXPECT_EQ(loaded.run.frames, 3u);
  EXPECT_EQ(loaded.run.resumes, 2);
  EXPECT_EQ(loaded.run.initial_momentum.z, -0.008);

  // A new solver of the model the saved case builds goes on from the file.
  const Model again = build_model(parse_case(loaded.case_toml, "checkpoint"));
  Solver b(again.setup, again.store);
  b.restore_state(loaded.solver);
  expect_same_state(saved, b.save_state());
  // The ghosts and the neighbour rows are those of the saving solver, entry
  // by entry (they were built where the particles stood at the last rebuild).
  ASSERT_EQ(b.particles().ghosts(), a.particles().ghosts());
  for (std::size_t g = 0; g < a.particles().ghosts(); ++g) {
    ASSERT_EQ(a.particles().ghost_link[g].source, b.particles().ghost_link[g].source) << g;
    ASSERT_EQ(a.particles().ghost_link[g].planes, b.particles().ghost_link[g].planes) << g;
  }
  EXPECT_TRUE(same_owned(a.particles().position, b.particles().position, a.particles().size()));
  EXPECT_EQ(a.neighbours().body.offset, b.neighbours().body.offset);
  EXPECT_EQ(a.neighbours().body.index, b.neighbours().body.index);
  EXPECT_EQ(a.neighbours().contact.offset, b.neighbours().contact.offset);
  EXPECT_EQ(a.neighbours().contact.index, b.neighbours().contact.index);

  const std::size_t rebuilds = a.neighbour_rebuilds();
  for (int k = 0; k < 40; ++k) {
    const double da = a.step(), db = b.step();
    ASSERT_EQ(std::memcmp(&da, &db, sizeof da), 0) << "step " << k;
  }
  EXPECT_GT(a.neighbour_rebuilds(), rebuilds)
      << "the lists should have been rebuilt after the save";
  const ParticleStore &pa = a.particles(), &pb = b.particles();
  const std::size_t n = pa.owned();
  EXPECT_TRUE(same_owned(pa.position, pb.position, n));
  EXPECT_TRUE(same_owned(pa.velocity, pb.velocity, n));
  EXPECT_TRUE(same_owned(pa.stress, pb.stress, n));
  EXPECT_TRUE(same_owned(pa.material_stress, pb.material_stress, n));
  EXPECT_TRUE(same_owned(pa.internal_energy, pb.internal_energy, n));
  EXPECT_TRUE(same_owned(pa.density, pb.density, n));
  EXPECT_TRUE(same_owned(pa.damage, pb.damage, n));
  EXPECT_TRUE(same_owned(pa.damage_time, pb.damage_time, n));
  expect_same_state(a.save_state(), b.save_state());
  // The case damages the plate in these steps, so the damage fields were exercised.
  EXPECT_GT(std::count_if(pa.damage.begin(), pa.damage.begin() + static_cast<long>(n),
                          [](std::uint8_t d) { return d != 0; }),
            0);
  if (saved_out) *saved_out = saved;
}

TEST(CheckpointTest, RoundTripThroughAFileContinuesBitIdentically) {
  expect_round_trip(laminate_case(), 40, "roundtrip");
}

// With matrix cracks that open, the crack sides are state: saved with the
// cracks open (some particle's crack entered), restored, and going on alike.
TEST(CheckpointTest, RoundTripWithOpenMatrixCracksContinuesBitIdentically) {
  const Case c = read_case(std::string(LAMINA_SOURCE_DIR) + "/cases/paper-coarse-600.toml",
                           {"target.size=[0.004, 0.004, 0.0016]", "model.skin_ratio=0.02",
                            "laminate.matrix_cracks_open=true"});
  SolverState saved;
  expect_round_trip(c, 40, "roundtrip-cracks", &saved);
  // The saved crack sides, particle by particle (the array is their bytes).
  const StateArray& sides = array_named(saved, "particles/crack_sides");
  bool open = false;
  for (std::size_t b = 0; b + sizeof(CrackSides) <= sides.bytes.size(); b += sizeof(CrackSides)) {
    CrackSides c;
    std::memcpy(&c, sides.bytes.data() + b, sizeof c);
    open = open || c.any_now();
  }
  EXPECT_TRUE(open) << "no crack open by the save";
}

TEST(CheckpointTest, StateHoldsEveryParticleField) {
  const Model model = build_model(laminate_case());
  const Solver solver(model.setup, model.store);
  const SolverState s = solver.save_state();
  // A copy of a store without ghosts holds exactly its owned particles, so
  // its bytes() (the store's own list of fields) must equal the sum over the
  // saved particle arrays: a field added to the store but not to the
  // checkpoint shows here (and at compile time in solver_state.cpp).
  const ParticleStore copy = model.store;
  ASSERT_EQ(copy.ghosts(), 0u);
  std::size_t saved = 0, particle_arrays = 0;
  for (const auto& a : s.arrays)
    if (a.name.starts_with("particles/")) {
      saved += a.bytes.size();
      ++particle_arrays;
    }
  EXPECT_EQ(saved, copy.bytes());
  EXPECT_EQ(particle_arrays, 31u);
  EXPECT_EQ(s.arrays.size(), 32u);  // and the reference positions
}

TEST(CheckpointTest, SavingAgainAllocatesNothing) {
  const Model model = build_model(laminate_case());
  Solver solver(model.setup, model.store);
  SolverState s;
  solver.save_state(s);
  std::vector<const std::byte*> where;
  for (const auto& a : s.arrays) where.push_back(a.bytes.data());
  const void* list = s.arrays.data();
  solver.step();
  solver.save_state(s);
  EXPECT_EQ(static_cast<const void*>(s.arrays.data()), list);
  for (std::size_t k = 0; k < s.arrays.size(); ++k)
    EXPECT_EQ(s.arrays[k].bytes.data(), where[k]) << s.arrays[k].name;
  EXPECT_EQ(s.steps, 1);
}

TEST(CheckpointTest, RestoreRefusesAStateOfAnotherModel) {
  const Model model = build_model(laminate_case());
  const Solver solver(model.setup, model.store);
  SolverState s = solver.save_state();
  const Model other = build_model(read_case(std::string(LAMINA_TEST_DATA) + "/cases/minimal.toml"));
  Solver minimal(other.setup, other.store);
  try {
    minimal.restore_state(s);
    FAIL() << "restored a state of another model";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("particles"), std::string::npos) << e.what();
  }
  Solver same(model.setup, model.store);
  s.arrays.pop_back();
  EXPECT_THROW(same.restore_state(s), InputError);
}

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}
void write_bytes(const fs::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary | std::ios::trunc) << bytes;
}

TEST(CheckpointTest, DamagedFilesAreRefusedNamingTheFile) {
  const Case c = laminate_case();
  const Model model = build_model(c);
  Solver solver(model.setup, model.store);
  solver.step();
  const SolverState saved = solver.save_state();
  const fs::path dir = temp_dir("damaged");
  const fs::path good = checkpoint_path(dir, saved.steps);
  write_checkpoint(good, saved, some_progress(), write_case_toml(c, "test"), "lamina test");
  const std::string bytes = read_bytes(good);
  const fs::path bad = dir / "bad.h5";
  auto expect_refused = [&](const std::string& what) {
    try {
      (void)read_checkpoint(bad);
      ADD_FAILURE() << what << ": read without complaint";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(bad.string()), std::string::npos) << e.what();
    }
  };

  for (std::size_t size : {std::size_t{0}, std::size_t{100}, bytes.size() / 2, bytes.size() - 1}) {
    write_bytes(bad, bytes.substr(0, size));
    expect_refused("truncated to " + std::to_string(size));
  }
  write_bytes(bad, "not a checkpoint\n");
  expect_refused("text");
  fs::remove(bad);
  expect_refused("missing");

  // A flipped bit inside the particle positions: the dataset's checksum fails.
  const Vec3 first = saved.arrays.front().name == "particles/position"
                         ? *reinterpret_cast<const Vec3*>(saved.arrays.front().bytes.data())
                         : Vec3{};
  const std::string pattern(reinterpret_cast<const char*>(&first), sizeof first);
  const std::size_t at = bytes.find(pattern);
  ASSERT_NE(at, std::string::npos) << "the positions should lie in the file as they are";
  std::string flipped = bytes;
  flipped[at + 5] = static_cast<char>(flipped[at + 5] ^ 0x10);
  write_bytes(bad, flipped);
  expect_refused("a bit flipped in particles/position");

  // A bit flipped anywhere is either refused or changes nothing that is read
  // (unused bytes): never a different state, never a crash.
  int refused = 0, flips = 0;
  for (std::size_t offset = 7; offset < bytes.size(); offset += bytes.size() / 97 + 1) {
    flipped = bytes;
    flipped[offset] = static_cast<char>(flipped[offset] ^ 0x04);
    write_bytes(bad, flipped);
    ++flips;
    try {
      const Checkpoint back = read_checkpoint(bad);
      expect_same_state(saved, back.solver);
      EXPECT_EQ(back.run.map_files, some_progress().map_files) << "offset " << offset;
    } catch (const InputError&) {
      ++refused;
    }
  }
  EXPECT_GT(refused, flips * 3 / 4) << refused << " of " << flips << " flips refused";
}

TEST(CheckpointTest, ListingSkipsTemporariesAndPruningKeepsTheNewest) {
  const fs::path dir = temp_dir("prune");
  for (long step : {5L, 40L, 1000000000L, 120L}) write_bytes(checkpoint_path(dir, step), "x");
  write_bytes(dir / "checkpoint-000000200.h5.tmp.12345", "partial");
  write_bytes(dir / "checkpoint-000000300.h5.damaged", "x");
  write_bytes(dir / "unstable-last-good-000000010.h5", "x");
  auto files = list_checkpoints(dir);
  ASSERT_EQ(files.size(), 4u);
  EXPECT_EQ(files[0].step, 1000000000L);
  EXPECT_EQ(files[1].step, 120);
  EXPECT_EQ(files[3].step, 5);
  EXPECT_EQ(checkpoint_path(dir, 40).filename(), "checkpoint-000000040.h5");
  prune_checkpoints(dir, 2);
  files = list_checkpoints(dir);
  ASSERT_EQ(files.size(), 2u);
  EXPECT_EQ(files[1].step, 120);
  EXPECT_FALSE(fs::exists(dir / "checkpoint-000000200.h5.tmp.12345"));
  EXPECT_TRUE(fs::exists(dir / "unstable-last-good-000000010.h5"));
  EXPECT_TRUE(list_checkpoints(dir / "missing").empty());
}

}  // namespace
}  // namespace lamina
