#pragma once
/// Orders particles along a space-filling curve so that neighbours in space
/// are near in memory: the pair loops then read their neighbours' fields from
/// cache instead of from far across the arrays (docs/performance.md).
#include <cstddef>
#include <vector>

#include "lamina/particles/store.hpp"

namespace lamina {

/// The permutation (for ParticleStore::permute) that sorts the owned
/// particles by the Morton (Z-order) code of their position on a grid of
/// `cell` (e.g. the smallest spacing), ties kept in their present order, so
/// that the order is deterministic.
std::vector<std::size_t> morton_order(const ParticleStore& store, double cell);

/// Reorder the owned particles of a store without ghosts along morton_order.
void sort_along_curve(ParticleStore& store, double cell);

}  // namespace lamina
