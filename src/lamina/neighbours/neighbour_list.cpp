#include "lamina/neighbours/neighbour_list.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace lamina {
namespace {

struct PairTest {
  const ParticleStore& s;
  const NeighbourCriteria& c;

  // 0: not a neighbour, 1: same body, 2: contact.
  int classify(std::size_t i, std::size_t j) const {
    const Vec3 d = s.position[i] - s.position[j];
    const double r2 = dot(d, d);
    if (s.body[i] == s.body[j]) {
      const double cut = c.support * 0.5 * (s.smoothing[i] + s.smoothing[j]) + c.skin;
      return r2 < cut * cut ? 1 : 0;
    }
    const double cut = c.contact_ratio * 0.5 * (s.spacing[i] + s.spacing[j]) + c.skin;
    return r2 < cut * cut ? 2 : 0;
  }
};

}  // namespace

void build_neighbour_lists(const ParticleStore& store, const NeighbourCriteria& criteria,
                           NeighbourLists& lists) {
  const std::size_t n = store.size(), owned = store.owned();
  lists.body.offset.assign(owned + 1, 0);
  lists.contact.offset.assign(owned + 1, 0);
  if (n == 0) {
    lists.body.index.clear();
    lists.contact.index.clear();
    return;
  }

  // Cell size: the largest cutoff of any pair.
  double hmax = 0.0, dpmax = 0.0;
  Vec3 lo{std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
          std::numeric_limits<double>::max()};
  Vec3 hi = -lo;
  for (std::size_t i = 0; i < n; ++i) {
    hmax = std::max(hmax, store.smoothing[i]);
    dpmax = std::max(dpmax, store.spacing[i]);
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], store.position[i][a]);
      hi[a] = std::max(hi[a], store.position[i][a]);
    }
  }
  double cell = std::max(criteria.support * hmax, criteria.contact_ratio * dpmax) + criteria.skin;
  // Keep the grid at most a few cells per particle even when particles fly apart.
  std::array<long, 3> dims{};
  for (;;) {
    long total = 1;
    for (int a = 0; a < 3; ++a) {
      dims[a] = std::max(1L, static_cast<long>(std::floor((hi[a] - lo[a]) / cell)) + 1);
      total *= dims[a];
    }
    if (total <= static_cast<long>(8 * n + 64)) break;
    cell *= 1.5;
  }
  const long ncell = dims[0] * dims[1] * dims[2];
  auto cell_of = [&](const Vec3& x) {
    long c[3];
    for (int a = 0; a < 3; ++a)
      c[a] = std::clamp(static_cast<long>((x[a] - lo[a]) / cell), 0L, dims[a] - 1);
    return (c[2] * dims[1] + c[1]) * dims[0] + c[0];
  };

  // Counting sort of particles by cell (stable: deterministic order).
  std::vector<std::uint32_t> cell_start(ncell + 1, 0), sorted(n);
  std::vector<long> cell_index(n);
  for (std::size_t i = 0; i < n; ++i) {
    cell_index[i] = cell_of(store.position[i]);
    ++cell_start[cell_index[i] + 1];
  }
  for (long c = 0; c < ncell; ++c) cell_start[c + 1] += cell_start[c];
  {
    std::vector<std::uint32_t> fill(cell_start.begin(), cell_start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) sorted[fill[cell_index[i]]++] = static_cast<std::uint32_t>(i);
  }

  const PairTest test{store, criteria};
  // Visit the neighbours of owned particle i in a fixed order; f(j, kind).
  auto visit = [&](std::size_t i, auto&& f) {
    const Vec3& x = store.position[i];
    long c[3];
    for (int a = 0; a < 3; ++a)
      c[a] = std::clamp(static_cast<long>((x[a] - lo[a]) / cell), 0L, dims[a] - 1);
    for (long dz = -1; dz <= 1; ++dz) {
      const long cz = c[2] + dz;
      if (cz < 0 || cz >= dims[2]) continue;
      for (long dy = -1; dy <= 1; ++dy) {
        const long cy = c[1] + dy;
        if (cy < 0 || cy >= dims[1]) continue;
        for (long dx = -1; dx <= 1; ++dx) {
          const long cx = c[0] + dx;
          if (cx < 0 || cx >= dims[0]) continue;
          const long k = (cz * dims[1] + cy) * dims[0] + cx;
          for (std::uint32_t p = cell_start[k]; p < cell_start[k + 1]; ++p) {
            const std::uint32_t j = sorted[p];
            if (j == i) continue;
            const int kind = test.classify(i, j);
            if (kind) f(j, kind);
          }
        }
      }
    }
  };

#pragma omp parallel for schedule(dynamic, 256)
  for (std::size_t i = 0; i < owned; ++i) {
    std::uint32_t nb = 0, nc = 0;
    visit(i, [&](std::uint32_t, int kind) { kind == 1 ? ++nb : ++nc; });
    lists.body.offset[i + 1] = nb;
    lists.contact.offset[i + 1] = nc;
  }
  // offsets[i+1] hold counts; shift into prefix sums.
  for (auto* list : {&lists.body, &lists.contact}) {
    auto& o = list->offset;
    for (std::size_t i = 0; i < owned; ++i) o[i + 1] += o[i];
    list->index.resize(o[owned]);
  }
#pragma omp parallel for schedule(dynamic, 256)
  for (std::size_t i = 0; i < owned; ++i) {
    std::uint32_t pb = lists.body.offset[i], pc = lists.contact.offset[i];
    visit(i, [&](std::uint32_t j, int kind) {
      if (kind == 1) lists.body.index[pb++] = j;
      else lists.contact.index[pc++] = j;
    });
    // Sorted rows make the result independent of the cell layout (and equal
    // to the brute-force list, entry by entry).
    std::sort(lists.body.index.begin() + lists.body.offset[i], lists.body.index.begin() + pb);
    std::sort(lists.contact.index.begin() + lists.contact.offset[i],
              lists.contact.index.begin() + pc);
  }
}

void build_neighbour_lists_brute_force(const ParticleStore& store,
                                       const NeighbourCriteria& criteria, NeighbourLists& lists) {
  const std::size_t n = store.size(), owned = store.owned();
  const PairTest test{store, criteria};
  for (auto* list : {&lists.body, &lists.contact}) {
    list->offset.assign(owned + 1, 0);
    list->index.clear();
  }
  for (std::size_t i = 0; i < owned; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      if (j == i) continue;
      const int kind = test.classify(i, j);
      if (kind == 1) lists.body.index.push_back(static_cast<std::uint32_t>(j));
      if (kind == 2) lists.contact.index.push_back(static_cast<std::uint32_t>(j));
    }
    lists.body.offset[i + 1] = static_cast<std::uint32_t>(lists.body.index.size());
    lists.contact.offset[i + 1] = static_cast<std::uint32_t>(lists.contact.index.size());
  }
}

}  // namespace lamina
