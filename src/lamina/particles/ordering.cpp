#include "lamina/particles/ordering.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace lamina {
namespace {

// Spread the low 21 bits of v so that two zero bits separate each (Morton 3-D).
std::uint64_t spread_bits(std::uint64_t v) {
  v &= 0x1fffff;
  v = (v | v << 32) & 0x1f00000000ffffULL;
  v = (v | v << 16) & 0x1f0000ff0000ffULL;
  v = (v | v << 8) & 0x100f00f00f00f00fULL;
  v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
  v = (v | v << 2) & 0x1249249249249249ULL;
  return v;
}

}  // namespace

std::vector<std::size_t> morton_order(const ParticleStore& store, double cell) {
  const std::size_t n = store.owned();
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = i;
  if (n == 0 || !(cell > 0.0)) return order;
  Vec3 lo{std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
          std::numeric_limits<double>::max()};
  for (std::size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], store.position[i][a]);
  std::vector<std::uint64_t> code(n);
  for (std::size_t i = 0; i < n; ++i) {
    std::uint64_t c = 0;
    for (int a = 0; a < 3; ++a) {
      const double k = std::floor((store.position[i][a] - lo[a]) / cell);
      c |= spread_bits(static_cast<std::uint64_t>(std::clamp(k, 0.0, 2097151.0))) << a;
    }
    code[i] = c;
  }
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return code[a] < code[b]; });
  return order;
}

void sort_along_curve(ParticleStore& store, double cell) {
  store.permute(morton_order(store, cell));
}

}  // namespace lamina
