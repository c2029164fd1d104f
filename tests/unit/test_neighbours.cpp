// The cell-linked list finds exactly the pairs that testing all pairs finds
// (style.md: keep the brute-force path and diff against it), for two bodies
// with mirror ghosts, and mirror ghosts carry the mirrored fields.
#include <gtest/gtest.h>

#include <random>

#include <omp.h>

#include "lamina/core/case.hpp"
#include "lamina/geometry/builders.hpp"
#include "lamina/neighbours/neighbour_list.hpp"

namespace lamina {
namespace {

// Two spacings unless `uniform` (the cell list then takes its constant-cutoff path).
ParticleStore random_store(std::size_t n, unsigned seed, bool uniform = false) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0e-3);
  ParticleStore s;
  for (std::size_t i = 0; i < n; ++i) {
    const double dp = i % 3 || uniform ? 0.05e-3 : 0.07e-3;
    s.add({u(rng), u(rng), u(rng)}, {u(rng), -u(rng), u(rng)}, 1.0, 1000.0, 1.2 * dp, dp, 0,
          static_cast<std::int32_t>(i % 2));
  }
  return s;
}

TEST(NeighbourTest, CellListEqualsBruteForceWithGhostsAndTwoBodies) {
  for (unsigned seed : {1u, 2u, 3u, 4u}) {
    ParticleStore s = random_store(1500, seed, seed == 4u);
    make_mirror_ghosts(s, symmetry_planes(Symmetry::quarter), 0.2e-3);
    ASSERT_GT(s.ghosts(), 0u);
    const NeighbourCriteria c{
        .support = 2.0, .contact_ratio = 1.0, .skin = 0.01e-3, .contact_skin = 0.02e-3};
    NeighbourLists cell, brute;
    build_neighbour_lists(s, c, cell);
    build_neighbour_lists_brute_force(s, c, brute);
    EXPECT_EQ(cell.body.offset, brute.body.offset);
    EXPECT_EQ(cell.body.index, brute.body.index);
    EXPECT_EQ(cell.contact.offset, brute.contact.offset);
    EXPECT_EQ(cell.contact.index, brute.contact.index);
    EXPECT_GT(cell.body.pairs(), 1000u);
    EXPECT_GT(cell.contact.pairs(), 100u);
  }
}

// A half list is the full list with each owned pair kept only in the row of
// its smaller index (owned-ghost pairs stay), from both builders, and it
// still reports the full list's neighbour count.
TEST(NeighbourTest, HalfListIsTheFullListAboveTheDiagonal) {
  ParticleStore s = random_store(1500, 7u);
  make_mirror_ghosts(s, symmetry_planes(Symmetry::quarter), 0.2e-3);
  NeighbourCriteria c{
      .support = 2.0, .contact_ratio = 1.0, .skin = 0.01e-3, .contact_skin = 0.02e-3};
  NeighbourLists full;
  build_neighbour_lists(s, c, full);
  c.half_body = true;
  NeighbourLists cell, brute;
  build_neighbour_lists(s, c, cell);
  build_neighbour_lists_brute_force(s, c, brute);
  EXPECT_TRUE(cell.body.half);
  EXPECT_FALSE(full.body.half);
  EXPECT_EQ(cell.body.offset, brute.body.offset);
  EXPECT_EQ(cell.body.index, brute.body.index);
  EXPECT_EQ(cell.contact.index, full.contact.index);  // the contact list stays full
  NeighbourList expected;
  expected.offset.push_back(0);
  std::size_t ghost_pairs = 0;
  for (std::size_t i = 0; i < s.owned(); ++i) {
    for (std::uint32_t p = full.body.offset[i]; p < full.body.offset[i + 1]; ++p) {
      const std::uint32_t j = full.body.index[p];
      if (j > i) expected.index.push_back(j);
      ghost_pairs += j >= s.owned();
    }
    expected.offset.push_back(static_cast<std::uint32_t>(expected.index.size()));
  }
  ASSERT_GT(ghost_pairs, 0u);
  EXPECT_EQ(cell.body.offset, expected.offset);
  EXPECT_EQ(cell.body.index, expected.index);
  EXPECT_EQ(cell.body.full_entries, full.body.index.size());
  EXPECT_EQ(brute.body.full_entries, full.body.index.size());
  EXPECT_DOUBLE_EQ(cell.body.mean_neighbours(), full.body.mean_neighbours());
  EXPECT_LT(cell.body.pairs(), 0.6 * full.body.pairs());
}

// A rebuild writes its rows into the old lists' storage, each chunk of
// particles in a slot of the old rows' share (neighbour_list.cpp, join_rows;
// one chunk on one thread, several on more). Whether the rows of a chunk now
// fit their slot or not, or the whole list its room, the lists are the
// brute-force lists, for any thread count; and a rebuild whose
// lists still fit keeps their storage (no second copy of them). Each stage
// also checks, by NeighbourList::last_join, the way of joining it was made
// to take, so that a change to how slots are shared cannot leave a path
// untested.
TEST(NeighbourTest, RebuildsIntoTheOldStorageEqualBruteForceAsRowsShift) {
  const int threads_before = omp_get_max_threads();
  for (int threads : {1, 2, 3}) {
    omp_set_num_threads(threads);
    ParticleStore s = random_store(2000, 11u, true);
    const std::size_t n = s.owned();
    const NeighbourCriteria c{.support = 2.0,
                              .contact_ratio = 1.0,
                              .skin = 0.01e-3,
                              .contact_skin = 0.02e-3,
                              .half_body = true};
    NeighbourLists cell;
    auto check = [&](const char* what) {
      SCOPED_TRACE(testing::Message() << threads << " threads, " << what);
      NeighbourLists brute;
      build_neighbour_lists_brute_force(s, c, brute);
      EXPECT_EQ(cell.body.offset, brute.body.offset);
      EXPECT_EQ(cell.body.index, brute.body.index);
      EXPECT_EQ(cell.contact.offset, brute.contact.offset);
      EXPECT_EQ(cell.contact.index, brute.contact.index);
      EXPECT_EQ(cell.body.full_entries, brute.body.full_entries);
    };
    const auto& join = cell.body.last_join;
    const bool several = threads > 1;
    // Particles [a, b) drawn towards the middle of the box (scale < 1: their
    // rows grow) or away from it.
    auto scale = [&](std::size_t a, std::size_t b, double k) {
      for (std::size_t i = a; i < b; ++i)
        s.position[i] =
            Vec3{0.5e-3, 0.5e-3, 0.5e-3} + k * (s.position[i] - Vec3{0.5e-3, 0.5e-3, 0.5e-3});
    };
    build_neighbour_lists(s, c, cell);
    check("first build");
    EXPECT_EQ(join.spilled, 0u);  // counted first: the rows fit their slots
    EXPECT_FALSE(join.grown);
    const std::uint32_t* storage = cell.body.index.data();
    build_neighbour_lists(s, c, cell);
    check("same particles");
    EXPECT_EQ(cell.body.index.data(), storage);
    EXPECT_EQ(join.spilled, 0u);
    EXPECT_EQ(join.moved_right, 0u);
    scale(0, n / 2, 0.8);  // the first ranges' rows outgrow their slots
    build_neighbour_lists(s, c, cell);
    check("first half drawn in");
    EXPECT_TRUE(join.grown);  // past the 5 % of room
    scale(0, n / 2, 1.25);
    scale(n / 2, n, 0.85);  // now the last ranges' rows grow, the first ones' shrink
    build_neighbour_lists(s, c, cell);
    check("second half drawn in");
    EXPECT_FALSE(join.grown);  // in place: the last ranges spill, the first ones move left
    EXPECT_EQ(join.spilled > 0, several);
    EXPECT_EQ(join.moved_left > 0, several);
    storage = cell.body.index.data();
    const std::size_t pairs = cell.body.pairs(), room = cell.body.index.capacity();
    scale(0, n, 1.1);
    build_neighbour_lists(s, c, cell);
    check("all spread out");
    ASSERT_LT(cell.body.pairs(), pairs);
    EXPECT_EQ(join.spilled, 0u);
    EXPECT_FALSE(join.grown);
    EXPECT_EQ(cell.body.index.data(), storage);
    scale(0, n / 2, 0.85);  // the first ranges outgrow their slots, the list not its room
    build_neighbour_lists(s, c, cell);
    check("first half drawn in again");
    ASSERT_LE(cell.body.pairs(), room);
    EXPECT_FALSE(join.grown);  // in place: the first ranges spill, the last ones move right
    EXPECT_EQ(join.spilled > 0, several);
    EXPECT_EQ(join.moved_right > 0, several);
    EXPECT_EQ(cell.body.index.data(), storage);
  }
  omp_set_num_threads(threads_before);
}

// The default skin (ModelSettings::skin_ratio, 0.15 of 2h) was chosen so
// that, at the default h = 1.2 dp, the listing distance 2.76 dp stays below
// the cubic lattice's next shell of neighbours (sqrt(8) dp): a lattice lists
// as many pairs as with a skin of 0.1, while 0.2 (2.88 dp) takes that shell in.
TEST(NeighbourTest, DefaultSkinListsNoMoreLatticePairsThanATenthOfTheSupport) {
  const double dp = 0.1e-3, h = ModelSettings{}.smoothing_ratio * dp;
  ParticleStore s;
  for (const Vec3& x : plate_lattice({2e-3, 2e-3, 1e-3}, dp, Symmetry::full))
    s.add(x, {}, 1.0, 1000.0, h, dp, 0, 0);
  auto pairs = [&](double skin_ratio) {
    const NeighbourCriteria c{.support = 2.0,
                              .contact_ratio = 1.0,
                              .skin = skin_ratio * 2.0 * h,
                              .contact_skin = 0.5 * dp};
    NeighbourLists l;
    build_neighbour_lists(s, c, l);
    return l.body.pairs();
  };
  const std::size_t tenth = pairs(0.1);
  EXPECT_EQ(pairs(ModelSettings{}.skin_ratio), tenth);
  EXPECT_GT(pairs(0.2), tenth);
}

TEST(NeighbourTest, MirrorGhostsCarryMirroredFields) {
  ParticleStore s;
  s.add({0.1e-3, 0.2e-3, -0.3e-3}, {1.0, 2.0, 3.0}, 1.0, 1000.0, 1e-4, 1e-4, 0, 0);
  s.stress[0] = {1.0, 2.0, 3.0, 4.0, 5.0, 6.0};  // xx yy zz yz xz xy
  const auto planes = symmetry_planes(Symmetry::quarter);
  make_mirror_ghosts(s, planes, 1.0e-3);
  ASSERT_EQ(s.ghosts(), 3u);  // across x, across y, and the corner image
  // Across x = 0: x and vx negated, and the shears with one x index (xy, xz).
  EXPECT_DOUBLE_EQ(s.position[1].x, -0.1e-3);
  EXPECT_DOUBLE_EQ(s.velocity[1].x, -1.0);
  EXPECT_DOUBLE_EQ(s.velocity[1].y, 2.0);
  EXPECT_DOUBLE_EQ(s.stress[1].xy, -6.0);
  EXPECT_DOUBLE_EQ(s.stress[1].xz, -5.0);
  EXPECT_DOUBLE_EQ(s.stress[1].yz, 4.0);
  // The corner image: both mirrors, so xy is back to +, xz and yz negated.
  const std::size_t corner = 3;
  EXPECT_DOUBLE_EQ(s.position[corner].x, -0.1e-3);
  EXPECT_DOUBLE_EQ(s.position[corner].y, -0.2e-3);
  EXPECT_DOUBLE_EQ(s.stress[corner].xy, 6.0);
  EXPECT_DOUBLE_EQ(s.stress[corner].xz, -5.0);
  EXPECT_DOUBLE_EQ(s.stress[corner].yz, -4.0);
  // Refreshing after the source moved keeps the images in step.
  s.position[0].x = 0.15e-3;
  s.velocity[0].x = -7.0;
  s.refresh_ghosts(planes);
  EXPECT_DOUBLE_EQ(s.position[1].x, -0.15e-3);
  EXPECT_DOUBLE_EQ(s.velocity[1].x, 7.0);
}

// The threads list a plane's images by ranges, laid end to end: the same
// ghosts in the same order for any thread count, each an image of what it
// names, across a plane it lies within range of (before the mirror).
TEST(NeighbourTest, MirrorGhostsAreTheSameForAnyThreadCount) {
  const int threads_before = omp_get_max_threads();
  const auto planes = symmetry_planes(Symmetry::quarter);
  const double range = 0.2e-3;
  ParticleStore one;
  for (int threads : {1, 2, 3}) {
    omp_set_num_threads(threads);
    ParticleStore s = random_store(3000, 5u);
    make_mirror_ghosts(s, planes, range);
    if (threads == 1) {
      one = s;
      ASSERT_GT(s.ghosts(), 500u);
      std::size_t corners = 0;
      for (std::size_t g = s.owned(); g < s.size(); ++g) {
        const GhostLink& link = s.ghost_link[g - s.owned()];
        Vec3 x = s.position[link.source];
        for (std::size_t k = 0; k < planes.size(); ++k) {
          if (!(link.planes & (1u << k))) continue;
          EXPECT_LT(std::abs(x[planes[k].axis] - planes[k].offset), range);
          x = mirror(x, planes[k]);
        }
        EXPECT_TRUE(s.position[g].x == x.x && s.position[g].y == x.y && s.position[g].z == x.z)
            << g;
        corners += link.planes == 3u;
      }
      EXPECT_GT(corners, 0u);
      continue;
    }
    SCOPED_TRACE(testing::Message() << threads << " threads");
    ASSERT_EQ(s.size(), one.size());
    for (std::size_t g = 0; g < s.ghosts(); ++g) {
      EXPECT_EQ(s.ghost_link[g].source, one.ghost_link[g].source);
      EXPECT_EQ(s.ghost_link[g].planes, one.ghost_link[g].planes);
    }
    for (std::size_t i = 0; i < s.size(); ++i) {
      for (int a = 0; a < 3; ++a) {
        EXPECT_EQ(s.position[i][a], one.position[i][a]) << i;
        EXPECT_EQ(s.velocity[i][a], one.velocity[i][a]) << i;
      }
      EXPECT_EQ(s.stress[i].xy, one.stress[i].xy) << i;
    }
    EXPECT_EQ(s.body, one.body);
  }
  omp_set_num_threads(threads_before);
}

}  // namespace
}  // namespace lamina
