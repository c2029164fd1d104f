#include "lamina/neighbours/neighbour_list.hpp"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cassert>
#include <cmath>
#include <cstring>
#include <limits>
#include <utility>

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

// Chunks of a rebuild per thread: enough that the last chunks even out the
// threads' finishing times, few enough that each holds thousands of rows.
constexpr std::size_t rebuild_chunks_per_thread = 32;
// The fewest particles in a chunk, so that taking one costs little beside its rows.
constexpr std::size_t min_rebuild_chunk = 256;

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
      v[out++] =
          lo + static_cast<std::uint32_t>(64 * w + static_cast<std::size_t>(std::countr_zero(b)));
    bits[w] = 0;
  }
  // A row never lists a particle twice (each cell is scanned once per row),
  // which is what lets the bitmap stand for the row.
  assert(out == n);
}

/// Where one chunk's rows go during a rebuild: its slot of the list's own
/// storage while they fit, and a buffer of its own from the first row that
/// does not. A row is written whole (sort_row needs it contiguous): `open`,
/// given an upper bound on its length (its candidates), hands out the slot
/// while that bound fits, and otherwise the caller's `staging` row, which
/// `close`, knowing the length, copies to the slot if it fits after all (a
/// first build's counted rows then fill their slots exactly) or to the buffer.
class RowSink {
 public:
  RowSink() = default;
  RowSink(std::uint32_t* slot, std::size_t room) : slot_(slot), room_(room) {}

  std::uint32_t* open(std::size_t at_most, std::uint32_t* staging) {
    if (!spilled_ && used_ + at_most <= room_) return slot_ + used_;
    staged_ = staging;
    return staging;
  }
  void close(std::size_t length) {
    if (staged_ == nullptr) {
      used_ += length;
      return;
    }
    const std::uint32_t* row = std::exchange(staged_, nullptr);
    if (!spilled_ && used_ + length <= room_) {
      std::copy_n(row, length, slot_ + used_);
      used_ += length;
      return;
    }
    spilled_ = true;
    if (spill_.size() < spill_used_ + length)
      spill_.resize(std::max(2 * spill_.size(), spill_used_ + length));
    std::copy_n(row, length, spill_.data() + spill_used_);
    spill_used_ += length;
  }

  std::size_t in_slot() const { return used_; }
  std::size_t spilled() const { return spill_used_; }
  const std::uint32_t* spill() const { return spill_.data(); }

 private:
  std::uint32_t* slot_ = nullptr;
  std::size_t room_ = 0, used_ = 0, spill_used_ = 0;
  bool spilled_ = false;
  const std::uint32_t* staged_ = nullptr;  // the open row, when it is not in the slot
  std::vector<std::uint32_t> spill_;
};

/// Join the chunks' rows, in chunk order, into `storage`, in whose slots
/// (chunk t's from slot[t]) they were written. When the list still fits,
/// that is in place: each slot's rows move to where they belong (right-moving
/// ones from the last, then left-moving ones from the first, so that none
/// overwrites rows not yet moved), then the spilled rows are copied behind
/// them; so a rebuild needs no second copy of the list. Otherwise the list
/// grows by 5 %, not by the doubling of insert(): the body list is a sixth of
/// the memory per particle.
NeighbourList::Join join_rows(std::vector<std::uint32_t>& storage,
                              const std::vector<std::size_t>& slot,
                              const std::vector<RowSink>& sinks) {
  const std::size_t nt = sinks.size();
  NeighbourList::Join join;
  std::vector<std::size_t> to(nt + 1, 0);  // where chunk t's rows begin in the joined list
  for (std::size_t t = 0; t < nt; ++t) {
    to[t + 1] = to[t] + sinks[t].in_slot() + sinks[t].spilled();
    join.spilled += sinks[t].spilled();
  }
  const std::size_t total = to[nt];
  auto move_slot = [&](std::size_t t) {
    if (to[t] == slot[t] || sinks[t].in_slot() == 0) return;
    std::memmove(storage.data() + to[t], storage.data() + slot[t],
                 sinks[t].in_slot() * sizeof(std::uint32_t));
    ++(to[t] > slot[t] ? join.moved_right : join.moved_left);
  };
  if (total <= storage.size()) {
    for (std::size_t t = nt; t-- > 0;)
      if (to[t] > slot[t]) move_slot(t);
    for (std::size_t t = 0; t < nt; ++t)
      if (to[t] < slot[t]) move_slot(t);
    for (std::size_t t = 0; t < nt; ++t)
      std::copy_n(sinks[t].spill(), sinks[t].spilled(),
                  storage.data() + to[t] + sinks[t].in_slot());
    storage.resize(total);
    return join;
  }
  join.grown = true;
  std::vector<std::uint32_t> grown;
  grown.reserve(total + total / 20);
  for (std::size_t t = 0; t < nt; ++t) {
    grown.insert(grown.end(), storage.data() + slot[t],
                 storage.data() + slot[t] + sinks[t].in_slot());
    grown.insert(grown.end(), sinks[t].spill(), sinks[t].spill() + sinks[t].spilled());
  }
  storage.swap(grown);
  return join;
}

}  // namespace

void build_neighbour_lists(const ParticleStore& store, const NeighbourCriteria& criteria,
                           NeighbourLists& lists) {
  const std::size_t n = store.size(), owned = store.owned();
  // The rows are listed in chunks of contiguous particles, which the threads
  // take as they come free: with equal shares of the particles, one thread
  // took up to two thirds longer than the other in some runs of the paper
  // case (equal shares of the listed pairs did no better, so it is not only
  // the work that differs). One chunk when there is one thread.
  const auto max_threads = static_cast<std::size_t>(omp_get_max_threads());
  const std::size_t chunks = std::max<std::size_t>(
      1, std::min(owned / min_rebuild_chunk,
                  max_threads > 1 ? rebuild_chunks_per_thread * max_threads : 1));
  const auto chunk_begin = [owned, chunks](std::size_t c) { return owned * c / chunks; };
  // The old rows' share of the list at each chunk's first particle: the new
  // rows are written where the old ones were, in slots of that share.
  auto old_share = [&](const NeighbourList& l) {
    std::vector<double> share;
    if (l.offset.size() == owned + 1 && l.offset[owned] > 0)
      for (std::size_t c = 0; c <= chunks; ++c)
        share.push_back(double(l.offset[chunk_begin(c)]) / double(l.offset[owned]));
    return share;
  };
  const std::vector<double> body_share = old_share(lists.body),
                            contact_share = old_share(lists.contact);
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
  double box_lo[3], box_hi[3];
  std::fill_n(box_lo, 3, std::numeric_limits<double>::max());
  std::fill_n(box_hi, 3, std::numeric_limits<double>::lowest());
#pragma omp parallel for schedule(static) reduction(min                        \
                                                    : hmin, dpmin, box_lo[:3]) \
    reduction(max                                                              \
              : hmax, dpmax, box_hi[:3])
  for (std::size_t i = 0; i < n; ++i) {
    hmin = std::min(hmin, store.smoothing[i]);
    hmax = std::max(hmax, store.smoothing[i]);
    dpmin = std::min(dpmin, store.spacing[i]);
    dpmax = std::max(dpmax, store.spacing[i]);
    for (int a = 0; a < 3; ++a) {
      box_lo[a] = std::min(box_lo[a], store.position[i][a]);
      box_hi[a] = std::max(box_hi[a], store.position[i][a]);
    }
  }
  const Vec3 lo{box_lo[0], box_lo[1], box_lo[2]}, hi{box_hi[0], box_hi[1], box_hi[2]};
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
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    long c[3];
    coords(store.position[i], c);
    cell_index[i] = static_cast<std::uint32_t>((c[2] * dims[1] + c[1]) * dims[0] + c[0]);
  }
  for (std::size_t i = 0; i < n; ++i) ++cell_start[cell_index[i] + 1];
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
#pragma omp parallel for schedule(static)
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

  // Each chunk lists a contiguous range of particles; the rows are then
  // joined in chunk order, so the result does not depend on the thread
  // count. They are written into the old lists' storage, which is free now:
  // chunk c's from where its share of it begins (the old rows' share of its
  // range, or its share of the particles), in a buffer of its own only when
  // they outgrow that (join_rows). A rebuild so needs no second copy of the
  // lists (that was 14 MB, a tenth of the paper case's memory). A first
  // build, with no old rows, counts the rows first, so that the storage is
  // allocated once, at its size, and the rows written into it as into a
  // rebuild's; it scans the particles twice, once in a run.
  const bool count_first = body_share.empty();
  std::vector<RowSink> body_sinks, contact_sinks;
  std::vector<std::size_t> body_slot, contact_slot;
  std::size_t ghost_pairs = 0;  // owned-ghost body pairs: listed once in a half list too
#pragma omp parallel reduction(+ : ghost_pairs)
  {
    std::vector<std::uint32_t> near(512);  // one row's candidates, as sorted positions
    std::vector<std::uint32_t>
        staging;  // the counting pass's rows, and rows that may not fit their slot
    std::vector<std::uint64_t> row_bits(row_bitmap_words, 0);
    for (int pass = count_first ? 0 : 1; pass < 2; ++pass) {
      const bool counting = pass == 0;
#pragma omp single
      {
        // Chunk u's slot begins at `share` u of the storage.
        auto place = [&](std::vector<std::uint32_t>& index, std::vector<double> share,
                         const std::vector<std::uint32_t>& counts, std::vector<std::size_t>& slot) {
          if (count_first) {
            // The counted rows' shares, and room for them and 5 % more.
            std::size_t total = 0;
            share.assign(chunks + 1, 0.0);
            for (std::size_t u = 0; u < chunks; ++u) {
              for (std::size_t i = chunk_begin(u); i < chunk_begin(u + 1); ++i)
                total += counts[i + 1];
              share[u + 1] = double(total);
            }
            for (double& x : share) x = total > 0 ? x / double(total) : 0.0;
            index.clear();
            index.reserve(total + total / 20);
          }
          index.resize(index.capacity());
          slot.resize(chunks + 1);
          for (std::size_t u = 0; u < chunks; ++u) {
            const double from = share.size() == chunks + 1 ? share[u] : double(u) / double(chunks);
            slot[u] = std::min(index.size(), static_cast<std::size_t>(from * double(index.size())));
          }
          slot[chunks] = index.size();
        };
        if (!counting) {
          place(lists.body.index, body_share, lists.body.offset, body_slot);
          place(lists.contact.index, contact_share, lists.contact.offset, contact_slot);
          body_sinks.assign(chunks, RowSink{});
          contact_sinks.assign(chunks, RowSink{});
        }
      }
#pragma omp for schedule(dynamic, 1)
      for (std::size_t ch = 0; ch < chunks; ++ch) {
        // The sinks are the chunk's own until it is done (writing a shared one's
        // counters would put the threads' stores in one cache line: two threads
        // took 12 ms each for half the particles that one thread lists in 11 ms).
        RowSink brow, crow;
        if (!counting) {
          brow =
              RowSink(lists.body.index.data() + body_slot[ch], body_slot[ch + 1] - body_slot[ch]);
          crow = RowSink(lists.contact.index.data() + contact_slot[ch],
                         contact_slot[ch + 1] - contact_slot[ch]);
        }
        for (std::size_t i = chunk_begin(ch); i < chunk_begin(ch + 1); ++i) {
          const Vec3 x = store.position[i];
          const int bi = store.body[i];
          long c[3];
          coords(x, c);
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
                  return q0 == q1 || (sorted[q1 - 1] < i &&
                                      cell_body[static_cast<std::size_t>(row + cx)] == bi);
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
                const bool other_row =
                    half & (j < i) & (sorted_body[p] == bi);  // listed in j's row
                near[m] = p;
                m += (r2 < max_cut2) & (j != i) & !other_row;
              }
            }
          }
          if (staging.size() < 2 * m) staging.resize(2 * m);
          std::uint32_t* brow_out = counting ? staging.data() : brow.open(m, staging.data());
          std::uint32_t* crow_out =
              counting ? staging.data() + m : crow.open(m, staging.data() + m);
          std::size_t nb = 0, nc = 0;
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
              brow_out[nb++] = j;
              ghost_pairs += !counting & (j >= owned);
            } else if (kind == 2) {
              crow_out[nc++] = j;
            }
          }
          lists.body.offset[i + 1] = static_cast<std::uint32_t>(nb);
          lists.contact.offset[i + 1] = static_cast<std::uint32_t>(nc);
          if (counting) continue;
          // Sorted rows make the result independent of the cell layout (and equal
          // to the brute-force list, entry by entry).
          sort_row(brow_out, nb, row_bits);
          sort_row(crow_out, nc, row_bits);
          brow.close(nb);
          crow.close(nc);
        }
        if (counting) continue;
        body_sinks[ch] = std::move(brow);
        contact_sinks[ch] = std::move(crow);
      }  // the loop's barrier: every chunk is listed
    }
#pragma omp single
    {
      for (auto* list : {&lists.body, &lists.contact}) {
        auto& o = list->offset;
        for (std::size_t i = 0; i < owned; ++i) o[i + 1] += o[i];
      }
    }
  }
  lists.body.last_join = join_rows(lists.body.index, body_slot, body_sinks);
  lists.contact.last_join = join_rows(lists.contact.index, contact_slot, contact_sinks);
  lists.body.full_entries =
      half ? 2 * lists.body.index.size() - ghost_pairs : lists.body.index.size();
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
  // Built row by row, no threads' rows to join.
  lists.body.last_join = {};
  lists.contact.last_join = {};
}

}  // namespace lamina
