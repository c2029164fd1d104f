#pragma once
/// The spatial partition of a distributed run (docs/parallel.md): recursive
/// coordinate bisection. The particles are cut in two along the longest side
/// of their bounding box, at the count that splits the ranks in proportion
/// (the lower half of the ranks takes floor(P/2)/P of the particles), and
/// each half again, until each rank has one box. The boxes cover all of
/// space (the outer ones reach to infinity), so a particle anywhere has an
/// owner, and part_of() walks the tree of cuts.
///
/// Built from the same points on every rank, the partition is the same on
/// every rank (the cuts are chosen by sorting, never by the order the points
/// come in), so it is never sent.
#include <array>
#include <cstddef>
#include <span>
#include <vector>

#include "lamina/core/tensor.hpp"

namespace lamina {

/// An axis-aligned box; infinite bounds where it reaches the outside.
struct DomainBox {
  Vec3 lo, hi;
  /// The distance from x to the box (0 inside).
  double distance(const Vec3& x) const;
};

class Decomposition {
 public:
  /// One part: all of space.
  Decomposition();
  /// `parts` boxes of about equal counts of `points`.
  static Decomposition recursive_bisection(std::span<const Vec3> points, int parts);

  int parts() const { return static_cast<int>(boxes_.size()); }
  /// The part whose box holds x (a point on a cut belongs to the upper side).
  int part_of(const Vec3& x) const;
  const DomainBox& box(int part) const { return boxes_[static_cast<std::size_t>(part)]; }

 private:
  struct Node {
    int axis = -1;     ///< -1: a leaf
    double cut = 0.0;  ///< x[axis] < cut goes to `lower`
    int lower = -1, upper = -1;
    int part = 0;  ///< a leaf's part
  };
  int build(std::vector<Vec3>& points, std::size_t begin, std::size_t end, int first_part,
            int parts, DomainBox box);
  std::vector<Node> nodes_;
  std::vector<DomainBox> boxes_;
};

}  // namespace lamina
