// Which pairs an open matrix crack cuts (crack_cut, particles/store.hpp): the
// pairs whose particles lie on either side of the crack's plane, from either
// particle and from a mirror image of the pair.
#include <gtest/gtest.h>

#include <vector>

#include "lamina/particles/store.hpp"

namespace lamina {
namespace {

constexpr double dp = 1e-4;

// The crack sides a line of particles along y holds once the particle of
// row `cracked` has cracked, as the solver enters it (build_crack_lines):
// the plane between rows cracked - 1 and cracked; the rows cracked and
// cracked + 1 count 0 and 1 rows to it on their - side, the rows cracked - 1
// and cracked - 2 count 0 and 1 on their + side.
CrackSides sides_of_row(int row, int cracked = 0) {
  CrackSides c;
  constexpr std::size_t plus = 2, minus = 3;  // axis y: slots 2 a + side
  const int k = row - cracked;
  if (k == 0) c.now[minus] = 0;
  if (k == 1) c.now[minus] = 1;
  if (k == -1) c.now[plus] = 0;
  if (k == -2) c.now[plus] = 1;
  return c;
}

TEST(CrackCutTest, CutsThePairsAcrossTheCrackPlaneAndNoOthers) {
  // Pairs within the support (two rows at the default h = 1.2 dp, four at
  // the largest, model.smoothing_ratio = 2), also offset along x and z.
  for (int ri = -5; ri <= 5; ++ri)
    for (int rj = -5; rj <= 5; ++rj)
      for (int ox : {-1, 0, 2})
        for (int oz : {0, 1}) {
          if (ri == rj || std::abs(ri - rj) > 4) continue;
          const Vec3 d{-ox * dp, (ri - rj) * dp, oz * dp};  // x_i - x_j
          const bool across = (ri < 0) != (rj < 0);
          const CrackSides ci = sides_of_row(ri), cj = sides_of_row(rj);
          EXPECT_EQ(crack_cut(ci.now, cj.now, d, dp), across) << ri << " " << rj;
          // The same from j's side.
          EXPECT_EQ(crack_cut(cj.now, ci.now, -1.0 * d, dp), across);
          // Nothing is cut along x: the crack's plane is normal to y.
          EXPECT_FALSE(crack_cut(ci.now, cj.now, Vec3{(ri - rj) * dp, 0.2 * dp, 0.0}, dp));
        }
  // Deformed by up to 40 % of a row, the rows are still told apart.
  EXPECT_TRUE(crack_cut(sides_of_row(-1).now, sides_of_row(0).now, Vec3{0.0, -0.6 * dp, 0.0}, dp));
  EXPECT_FALSE(
      crack_cut(sides_of_row(-1).now, sides_of_row(0).now, Vec3{0.3 * dp, -0.4 * dp, 0.0}, dp));
  // Without a crack nothing is cut.
  const CrackSides none;
  EXPECT_FALSE(crack_cut(none.now, none.now, Vec3{0.0, dp, 0.0}, dp));
}

TEST(CrackCutTest, AMirrorImageOfAPairIsCutAsThePairIs) {
  // The mirror plane y = 0 (the quarter model's) below rows 0 and 1 at y =
  // 0.5 dp and 1.5 dp, their images at -0.5 dp and -1.5 dp. A crack at row
  // 0 lies on the plane; one at row 1 between rows 0 and 1.
  const std::vector<MirrorPlane> planes{{1, 0.0}, {0, 0.0}};
  const MirrorImage across_y(planes, 1u), across_x(planes, 2u);
  for (int cracked : {0, 1})
    for (int ri = 0; ri <= 1; ++ri)
      for (int rj = 0; rj <= 1; ++rj) {
        // Pair (i, image of j) and its image (image of i, j).
        const Vec3 xi{0.0, (ri + 0.5) * dp, 0.0}, xj{dp, (rj + 0.5) * dp, 0.0};
        const CrackSides ci = sides_of_row(ri, cracked), cj = sides_of_row(rj, cracked);
        const bool cut = crack_cut(ci.now, across_y(cj).now, xi - across_y.point(xj), dp);
        EXPECT_EQ(crack_cut(across_y(ci).now, cj.now, across_y.point(xi) - xj, dp), cut);
        // The crack's plane (y = cracked dp) separates i from the image of j
        // where i lies above it; its image (y = -cracked dp) where the image
        // of j lies below that.
        EXPECT_EQ(cut, ri >= cracked || rj >= cracked) << cracked << ": " << ri << " " << rj;
        // A mirror across x leaves the y sides as they are.
        EXPECT_EQ(across_x(ci), ci);
      }
}

}  // namespace
}  // namespace lamina
