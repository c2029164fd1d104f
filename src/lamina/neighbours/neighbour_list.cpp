#include "lamina/neighbours/neighbour_list.hpp"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cassert>
#include <cmath>
#include <limits>

#include <omp.h>

namespace lamina {
namespace {

// Unique over the process, so that a schedule derived from one list is never
// taken for another's, even one built later at the same address.
std::uint64_t next_generation() {
  static std::atomic<std::uint64_t> counter{0};
  return ++counter;
}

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
    const double cut = c.contact_ratio * 0.5 * (s.spacing[i] + s.spacing[j]) + c.contact_skin;
    return r2 < cut * cut ? 2 : 0;
  }
};

// Sort a row of distinct indices. A row's indices lie within a few slabs of
// the lattice of each other, so a bitmap over [min, max] sorts it: set a bit
// per value, then read the set bits back in order, clearing the words as it
// goes. std::sort's comparisons mispredict once the lattice has been shaken
// by the impact (its share of a rebuild grew from 3.4 to 10 ms over an
// iso-plate run); it remains for rows spread wider than the bitmap.
constexpr std::size_t row_bitmap_words = 512;  // 32,768 indices

void sort_row(std::uint32_t* v, std::size_t n, std::vector<std::uint64_t>& bitmap) {
  if (n < 2) return;
  std::uint32_t lo = v[0], hi = v[0];
  for (std::size_t k = 1; k < n; ++k) {
    lo = std::min(lo, v[k]);
    hi = std::max(hi, v[k]);
  }
  const std::size_t words = (hi - lo) / 64 + 1;
  if (words > bitmap.size()) {
    std::sort(v, v + n);
    return;
  }
  std::uint64_t* bits = bitmap.data();
  for (std::size_t k = 0; k < n; ++k) {
    const std::uint32_t d = v[k] - lo;
    bits[d / 64] |= std::uint64_t{1} << (d % 64);
  }
  std::size_t out = 0;
  for (std::size_t w = 0; w < words; ++w) {
    for (std::uint64_t b = bits[w]; b != 0; b &= b - 1)
      v[out++] = lo + static_cast<std::uint32_t>(64 * w + static_cast<std::size_t>(std::countr_zero(b)));
    bits[w] = 0;
  }
  // A row never lists a particle twice (each cell is scanned once per row),
  // which is what lets the bitmap stand for the row.
  assert(out == n);
}

}  // namespace

void build_neighbour_lists(const ParticleStore& store, const NeighbourCriteria& criteria,
                           NeighbourLists& lists) {
  const std::size_t n = store.size(), owned = store.owned();
  lists.body.offset.assign(owned + 1, 0);
  lists.contact.offset.assign(owned + 1, 0);
  lists.body.half = criteria.half_body;
  lists.contact.half = false;
  lists.body.generation = next_generation();
  lists.contact.generation = next_generation();
  if (n == 0) {
    lists.body.index.clear();
    lists.contact.index.clear();
    lists.body.full_entries = lists.contact.full_entries = 0;
    return;
  }

  double hmin = std::numeric_limits<double>::max(), hmax = 0.0;
  double dpmin = std::numeric_limits<double>::max(), dpmax = 0.0;
  Vec3 lo{std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
          std::numeric_limits<double>::max()};
  Vec3 hi = -lo;
  for (std::size_t i = 0; i < n; ++i) {
    hmin = std::min(hmin, store.smoothing[i]);
    hmax = std::max(hmax, store.smoothing[i]);
    dpmin = std::min(dpmin, store.spacing[i]);
    dpmax = std::max(dpmax, store.spacing[i]);
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], store.position[i][a]);
      hi[a] = std::max(hi[a], store.position[i][a]);
    }
  }
  // Cells of half the largest cutoff, searched two cells each way: the 5^3
  // block holds about 40 % fewer candidates than the 3^3 block of full-size
  // cells, and each of its 25 rows along x is one contiguous run of the
  // cell-sorted particles.
  const double cutoff = std::max(criteria.support * hmax + criteria.skin,
                                 criteria.contact_ratio * dpmax + criteria.contact_skin);
  double cell = 0.5 * cutoff;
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
  auto coords = [&](const Vec3& x, long c[3]) {
    for (int a = 0; a < 3; ++a)
      c[a] = std::clamp(static_cast<long>((x[a] - lo[a]) / cell), 0L, dims[a] - 1);
  };

  // Counting sort of particles by cell (stable: deterministic order), with
  // the positions copied in that order so the candidate scan reads memory
  // front to back.
  std::vector<std::uint32_t> cell_start(ncell + 1, 0), sorted(n);
  std::vector<std::uint32_t> cell_index(n);
  for (std::size_t i = 0; i < n; ++i) {
    long c[3];
    coords(store.position[i], c);
    cell_index[i] = static_cast<std::uint32_t>((c[2] * dims[1] + c[1]) * dims[0] + c[0]);
    ++cell_start[cell_index[i] + 1];
  }
  for (long c = 0; c < ncell; ++c) cell_start[c + 1] += cell_start[c];
  std::vector<Vec3> sorted_position(n);
  std::vector<std::int32_t> sorted_body(n);
  {
    std::vector<std::uint32_t> fill(cell_start.begin(), cell_start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t p = fill[cell_index[i]]++;
      sorted[p] = static_cast<std::uint32_t>(i);
      sorted_position[p] = store.position[i];
      sorted_body[p] = store.body[i];
    }
  }
  // For a half list: the body of each cell's particles (-1 where they are of
  // several bodies). A cell of i's body whose largest index is below i holds
  // only pairs listed in the other particle's row, and no contact pairs, so
  // the scan skips it: about half the block. (Indices increase within a cell:
  // the counting sort is stable.)
  const bool half = criteria.half_body;
  std::vector<std::int32_t> cell_body;
  if (half) {
    cell_body.assign(static_cast<std::size_t>(ncell), -1);
    for (long c = 0; c < ncell; ++c) {
      const std::uint32_t q0 = cell_start[c], q1 = cell_start[c + 1];
      if (q0 == q1) continue;
      const std::int32_t b = store.body[sorted[q0]];
      bool one = true;
      for (std::uint32_t q = q0 + 1; q < q1 && one; ++q) one = store.body[sorted[q]] == b;
      cell_body[static_cast<std::size_t>(c)] = one ? b : -1;
    }
  }

  // One h and one dp (the usual single lattice): the two cutoffs are constants.
  const bool uniform = hmin == hmax && dpmin == dpmax;
  const double body_cut = criteria.support * hmax + criteria.skin;
  const double contact_cut = criteria.contact_ratio * dpmax + criteria.contact_skin;
  const double body_cut2 = body_cut * body_cut, contact_cut2 = contact_cut * contact_cut;
  const double max_cut2 = std::max(body_cut2, contact_cut2);
  const PairTest test{store, criteria};

  // Each thread lists a contiguous range of particles into its own buffers;
  // the rows are then joined in thread order, so the result does not depend
  // on the thread count.
  const int max_threads = omp_get_max_threads();
  std::vector<std::vector<std::uint32_t>> body_rows(max_threads), contact_rows(max_threads);
  // The first thread's rows open the list: it writes them into the old
  // list's storage, which is free now, and the other threads' rows are
  // appended to them. Only those need a buffer of their own, which keeps a
  // rebuild's extra memory to (threads - 1) / threads of a list.
  body_rows[0].swap(lists.body.index);
  contact_rows[0].swap(lists.contact.index);
  std::size_t ghost_pairs = 0;  // owned-ghost body pairs: listed once in a half list too
#pragma omp parallel reduction(+ : ghost_pairs)
  {
    const int t = omp_get_thread_num(), nt = omp_get_num_threads();
    const std::size_t begin = owned * static_cast<std::size_t>(t) / static_cast<std::size_t>(nt);
    const std::size_t end = owned * static_cast<std::size_t>(t + 1) / static_cast<std::size_t>(nt);
    // The rows go into vectors of the thread's own (swapped in and out of
    // the shared arrays): push_back on body_rows[t] itself would update the
    // vector's end pointer in a cache line it shares with its neighbours',
    // and the threads' scans would stall each other on it (two threads took
    // 12 ms each for half the particles that one thread lists in 11 ms).
    std::vector<std::uint32_t> brow, crow;
    brow.swap(body_rows[t]);
    crow.swap(contact_rows[t]);
    brow.clear();
    crow.clear();
    std::vector<std::uint32_t> near(512);  // one row's candidates, as sorted positions
    std::vector<std::uint64_t> row_bits(row_bitmap_words, 0);
    brow.reserve((end - begin) * (half ? 40 : 80));
    for (std::size_t i = begin; i < end; ++i) {
      const Vec3 x = store.position[i];
      const int bi = store.body[i];
      long c[3];
      coords(x, c);
      const std::size_t b0 = brow.size(), c0 = crow.size();
      std::size_t m = 0;  // candidates gathered in `near`
      const long x0 = std::max(c[0] - 2, 0L), x1 = std::min(c[0] + 2, dims[0] - 1);
      for (long cz = std::max(c[2] - 2, 0L); cz <= std::min(c[2] + 2, dims[2] - 1); ++cz) {
        for (long cy = std::max(c[1] - 2, 0L); cy <= std::min(c[1] + 2, dims[1] - 1); ++cy) {
          const long row = (cz * dims[1] + cy) * dims[0];
          std::uint32_t p0 = cell_start[row + x0], p1 = cell_start[row + x1 + 1];
          if (half) {
            // Trim the run's leading and trailing cells that hold only
            // particles of i's body below i (the cells between are scanned).
            long a = x0, z = x1;
            auto skip = [&](long cx) {
              const std::uint32_t q0 = cell_start[row + cx], q1 = cell_start[row + cx + 1];
              return q0 == q1 || (sorted[q1 - 1] < i && cell_body[static_cast<std::size_t>(row + cx)] == bi);
            };
            while (a <= z && skip(a)) ++a;
            while (z >= a && skip(z)) --z;
            if (a > z) continue;
            p0 = cell_start[row + a];
            p1 = cell_start[row + z + 1];
          }
          // Gather the candidates within the larger cutoff branch-free (j
          // itself and, for a half list, j of i's body below i left out):
          // once the lattice has been shaken by the impact, which candidate
          // falls inside is no pattern a branch predictor can learn, and
          // the branching scan took twice as long late in a run as at its
          // start (12 to 27 ms a rebuild on iso-plate, one thread).
          if (near.size() < m + (p1 - p0)) near.resize(2 * (m + (p1 - p0)));
          for (std::uint32_t p = p0; p < p1; ++p) {
            const Vec3 d = x - sorted_position[p];
            const double r2 = dot(d, d);
            const std::uint32_t j = sorted[p];
            const bool other_row = half & (j < i) & (sorted_body[p] == bi);  // listed in j's row
            near[m] = p;
            m += (r2 < max_cut2) & (j != i) & !other_row;
          }
        }
      }
      for (std::size_t q = 0; q < m; ++q) {
        const std::uint32_t p = near[q];
        const std::uint32_t j = sorted[p];
        int kind;
        if (uniform) {
          const Vec3 d = x - sorted_position[p];
          const double r2 = dot(d, d);
          kind = sorted_body[p] == bi ? (r2 < body_cut2 ? 1 : 0) : (r2 < contact_cut2 ? 2 : 0);
        } else {
          kind = test.classify(i, j);
        }
        if (kind == 1) {
          brow.push_back(j);
          ghost_pairs += j >= owned;
        } else if (kind == 2) {
          crow.push_back(j);
        }
      }
      // Sorted rows make the result independent of the cell layout (and equal
      // to the brute-force list, entry by entry).
      sort_row(brow.data() + b0, brow.size() - b0, row_bits);
      sort_row(crow.data() + c0, crow.size() - c0, row_bits);
      lists.body.offset[i + 1] = static_cast<std::uint32_t>(brow.size() - b0);
      lists.contact.offset[i + 1] = static_cast<std::uint32_t>(crow.size() - c0);
    }
    body_rows[t].swap(brow);
    contact_rows[t].swap(crow);
#pragma omp barrier
#pragma omp single
    {
      for (auto* list : {&lists.body, &lists.contact}) {
        auto& o = list->offset;
        for (std::size_t i = 0; i < owned; ++i) o[i + 1] += o[i];
      }
    }
  }
  for (int pass = 0; pass < 2; ++pass) {
    NeighbourList& list = pass == 0 ? lists.body : lists.contact;
    auto& rows = pass == 0 ? body_rows : contact_rows;
    const std::size_t total = list.offset[owned];
    std::vector<std::uint32_t>& index = rows[0];
    // Grow by 5 % when the list outgrows its room, not by the doubling of
    // insert(): the body list is a sixth of the memory per particle.
    if (total > index.capacity()) {
      std::vector<std::uint32_t> grown;
      grown.reserve(total + total / 20);
      grown.assign(index.begin(), index.end());
      index.swap(grown);
    }
    for (int t = 1; t < max_threads; ++t) {
      index.insert(index.end(), rows[t].begin(), rows[t].end());
      std::vector<std::uint32_t>().swap(rows[t]);
    }
    list.index.swap(index);
  }
  lists.body.full_entries = half ? 2 * lists.body.index.size() - ghost_pairs : lists.body.index.size();
  lists.contact.full_entries = lists.contact.index.size();
}

void build_neighbour_lists_brute_force(const ParticleStore& store,
                                       const NeighbourCriteria& criteria, NeighbourLists& lists) {
  const std::size_t n = store.size(), owned = store.owned();
  const PairTest test{store, criteria};
  for (auto* list : {&lists.body, &lists.contact}) {
    list->offset.assign(owned + 1, 0);
    list->index.clear();
    list->generation = next_generation();
  }
  lists.body.half = criteria.half_body;
  lists.contact.half = false;
  std::size_t ghost_pairs = 0;
  for (std::size_t i = 0; i < owned; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      if (j == i) continue;
      const int kind = test.classify(i, j);
      if (kind == 1 && !(criteria.half_body && j < i)) {
        lists.body.index.push_back(static_cast<std::uint32_t>(j));
        ghost_pairs += j >= owned;
      }
      if (kind == 2) lists.contact.index.push_back(static_cast<std::uint32_t>(j));
    }
    lists.body.offset[i + 1] = static_cast<std::uint32_t>(lists.body.index.size());
    lists.contact.offset[i + 1] = static_cast<std::uint32_t>(lists.contact.index.size());
  }
  lists.body.full_entries =
      criteria.half_body ? 2 * lists.body.index.size() - ghost_pairs : lists.body.index.size();
  lists.contact.full_entries = lists.contact.index.size();
}

}  // namespace lamina
