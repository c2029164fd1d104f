#pragma once
/// Neighbour lists for the pair loops: for every owned particle i, the
/// particles j (owned or ghost) that may interact with it, in compressed
/// sparse rows. Two lists are kept, so that the SPH loop and the contact loop
/// each run without a per-pair branch on the body:
///   - `body`: pairs within one body, closer than 2 h_ij + skin;
///   - `contact`: pairs of different bodies, closer than d0_ij + skin.
/// Lists are "full" (j in i's row and i in j's row), so that each particle's
/// sums are written by one thread only and results do not depend on the
/// thread count.
#include <cstdint>
#include <vector>

#include "lamina/particles/store.hpp"

namespace lamina {

struct NeighbourList {
  std::vector<std::uint32_t> offset;  ///< owned + 1 entries
  std::vector<std::uint32_t> index;   ///< neighbours of i: index[offset[i] .. offset[i+1])

  std::size_t pairs() const { return index.size(); }
  double mean_neighbours() const {
    return offset.size() > 1 ? double(index.size()) / double(offset.size() - 1) : 0.0;
  }
};

/// How far apart a pair may be and still be listed.
struct NeighbourCriteria {
  double support = 2.0;        ///< kernel support in units of h
  double contact_ratio = 1.0;  ///< contact distance d0 = ratio x mean spacing
  double skin = 0.0;           ///< m, extra distance so the body list survives a few steps
  /// m, the same for the contact list. Contact pairs close at the impact
  /// speed, so they use up a skin much faster than pairs within a body; the
  /// contact list is short, so a wider skin costs little.
  double contact_skin = 0.0;
};

struct NeighbourLists {
  NeighbourList body;
  NeighbourList contact;
};

/// Build both lists with a cell-linked list (cell size = largest cutoff), in parallel.
void build_neighbour_lists(const ParticleStore& store, const NeighbourCriteria& criteria,
                           NeighbourLists& lists);

/// The same lists by testing all pairs: the O(N^2) reference that the cell
/// list is checked against (style.md: keep the brute-force path).
void build_neighbour_lists_brute_force(const ParticleStore& store,
                                       const NeighbourCriteria& criteria, NeighbourLists& lists);

}  // namespace lamina
