#include "lamina/parallel/decomposition.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace lamina {

double DomainBox::distance(const Vec3& x) const {
  double d2 = 0.0;
  for (int a = 0; a < 3; ++a) {
    const double below = lo[a] - x[a], above = x[a] - hi[a];
    const double d = std::max({below, above, 0.0});
    d2 += d * d;
  }
  return std::sqrt(d2);
}

namespace {
DomainBox everything() {
  constexpr double inf = std::numeric_limits<double>::infinity();
  return {{-inf, -inf, -inf}, {inf, inf, inf}};
}
}  // namespace

Decomposition::Decomposition() : nodes_{Node{}}, boxes_{everything()} {}

Decomposition Decomposition::recursive_bisection(std::span<const Vec3> points, int parts) {
  if (parts < 1) throw std::invalid_argument("a decomposition needs at least one part");
  Decomposition d;
  d.nodes_.clear();
  d.boxes_.assign(static_cast<std::size_t>(parts), everything());
  std::vector<Vec3> work(points.begin(), points.end());
  d.build(work, 0, work.size(), 0, parts, everything());
  return d;
}

int Decomposition::build(std::vector<Vec3>& points, std::size_t begin, std::size_t end,
                         int first_part, int parts, DomainBox box) {
  const int index = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  if (parts == 1) {
    nodes_[static_cast<std::size_t>(index)].part = first_part;
    boxes_[static_cast<std::size_t>(first_part)] = box;
    return index;
  }
  // The longest side of the points' bounding box (x for none, or a tie).
  Vec3 lo{std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
          std::numeric_limits<double>::max()};
  Vec3 hi = -1.0 * lo;
  for (std::size_t i = begin; i < end; ++i)
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], points[i][a]);
      hi[a] = std::max(hi[a], points[i][a]);
    }
  int axis = 0;
  for (int a = 1; a < 3; ++a)
    if (end > begin && hi[a] - lo[a] > hi[axis] - lo[axis]) axis = a;
  const int lower_parts = parts / 2;
  const std::size_t n = end - begin;
  const std::size_t k = n * static_cast<std::size_t>(lower_parts) / static_cast<std::size_t>(parts);
  // Sorted along the axis (ties by the other coordinates: the same cut
  // whatever order the points came in).
  std::sort(points.begin() + static_cast<long>(begin), points.begin() + static_cast<long>(end),
            [axis](const Vec3& a, const Vec3& b) {
              const int b1 = (axis + 1) % 3, b2 = (axis + 2) % 3;
              if (a[axis] != b[axis]) return a[axis] < b[axis];
              if (a[b1] != b[b1]) return a[b1] < b[b1];
              return a[b2] < b[b2];
            });
  // The cut halfway between the k-th point and the one before; where the
  // points there share a coordinate (a lattice plane), the plane goes up.
  double cut = 0.0;
  if (n == 0)
    cut = 0.0;
  else if (k == 0)
    cut = points[begin][axis];
  else if (k >= n)
    cut = std::nextafter(points[end - 1][axis], std::numeric_limits<double>::infinity());
  else
    cut = 0.5 * (points[begin + k - 1][axis] + points[begin + k][axis]);
  // The points that part_of() sends down: those below the cut.
  std::size_t split = begin;
  while (split < end && points[split][axis] < cut) ++split;
  DomainBox lower_box = box, upper_box = box;
  lower_box.hi[axis] = cut;
  upper_box.lo[axis] = cut;
  nodes_[static_cast<std::size_t>(index)].axis = axis;
  nodes_[static_cast<std::size_t>(index)].cut = cut;
  const int lower = build(points, begin, split, first_part, lower_parts, lower_box);
  const int upper =
      build(points, split, end, first_part + lower_parts, parts - lower_parts, upper_box);
  nodes_[static_cast<std::size_t>(index)].lower = lower;
  nodes_[static_cast<std::size_t>(index)].upper = upper;
  return index;
}

int Decomposition::part_of(const Vec3& x) const {
  int node = 0;
  while (nodes_[static_cast<std::size_t>(node)].axis >= 0) {
    const Node& nd = nodes_[static_cast<std::size_t>(node)];
    node = x[nd.axis] < nd.cut ? nd.lower : nd.upper;
  }
  return nodes_[static_cast<std::size_t>(node)].part;
}

}  // namespace lamina
