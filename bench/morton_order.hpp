#pragma once
// Points in Morton (Z-order) order, for the micro-benchmarks that show the
// lattice order is faster (docs/performance.md, "Tried and left out"). The
// library keeps its lattice order; this lives with the benchmark that
// measures the alternative, not in the production code.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "lamina/core/tensor.hpp"

namespace lamina::bench {

// Spread the low 21 bits of v so that two zero bits separate each (Morton 3-D).
inline std::uint64_t spread_bits(std::uint64_t v) {
  v &= 0x1fffff;
  v = (v | v << 32) & 0x1f00000000ffffULL;
  v = (v | v << 16) & 0x1f0000ff0000ffULL;
  v = (v | v << 8) & 0x100f00f00f00f00fULL;
  v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
  v = (v | v << 2) & 0x1249249249249249ULL;
  return v;
}

// `points` sorted by the Morton code of their cell on a grid of `cell`, ties
// kept in their order (a stable sort), so that the order is deterministic.
inline std::vector<Vec3> morton_sorted(std::vector<Vec3> points, double cell) {
  if (points.empty() || !(cell > 0.0)) return points;
  Vec3 lo{std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
          std::numeric_limits<double>::max()};
  for (const Vec3& p : points)
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], p[a]);
  const auto code = [&](const Vec3& p) {
    std::uint64_t c = 0;
    for (int a = 0; a < 3; ++a) {
      const double k = std::floor((p[a] - lo[a]) / cell);
      c |= spread_bits(static_cast<std::uint64_t>(std::clamp(k, 0.0, 2097151.0))) << a;
    }
    return c;
  };
  std::stable_sort(points.begin(), points.end(),
                   [&](const Vec3& a, const Vec3& b) { return code(a) < code(b); });
  return points;
}

}  // namespace lamina::bench
