#include "lamina/parallel/communicator.hpp"

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "lamina/core/clock.hpp"

#ifdef LAMINA_HAVE_MPI
#define OMPI_SKIP_MPICXX 1  // the C bindings only
#include <mpi.h>
#endif

namespace lamina {
namespace {

CommunicationStats stats;

#ifdef LAMINA_HAVE_MPI
/// Adds the wall time of its scope, one call and `bytes` sent to the stats.
class Timed {
 public:
  explicit Timed(std::size_t bytes) : t0_(std::chrono::steady_clock::now()) {
    stats.bytes_sent += bytes;
    ++stats.calls;
  }
  ~Timed() { stats.seconds += seconds_since(t0_); }
  Timed(const Timed&) = delete;
  Timed& operator=(const Timed&) = delete;

 private:
  std::chrono::steady_clock::time_point t0_;
};
#endif

#ifdef LAMINA_HAVE_MPI
bool& initialised_here() {
  static bool flag = false;
  return flag;
}
#endif

#ifdef LAMINA_HAVE_MPI
MPI_Comm handle(bool world) { return world ? MPI_COMM_WORLD : MPI_COMM_SELF; }

void check(int rc, const char* what) {
  if (rc != MPI_SUCCESS) throw std::runtime_error(std::string("MPI: ") + what + " failed");
}

/// Each rank's piece of a gather in bytes, and where each begins, on every
/// rank (or on rank 0 alone, `to_root`). Counts are MPI ints: a piece over
/// 2 GB would need a derived type.
struct Pieces {
  int count = 0;  ///< this rank's
  std::vector<int> counts, offsets;
};

Pieces piece_sizes(std::size_t mine, MPI_Comm comm, int size, bool to_root) {
  if (mine > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    throw std::runtime_error("MPI: one rank's piece of a gather is over 2 GB");
  Pieces p;
  p.count = static_cast<int>(mine);
  p.counts.assign(static_cast<std::size_t>(size), 0);
  p.offsets.assign(p.counts.size() + 1, 0);
  if (to_root)
    check(MPI_Gather(&p.count, 1, MPI_INT, p.counts.data(), 1, MPI_INT, 0, comm), "MPI_Gather");
  else
    check(MPI_Allgather(&p.count, 1, MPI_INT, p.counts.data(), 1, MPI_INT, comm), "MPI_Allgather");
  for (std::size_t r = 0; r < p.counts.size(); ++r) p.offsets[r + 1] = p.offsets[r] + p.counts[r];
  return p;
}
#endif

}  // namespace

const CommunicationStats& communication_stats() { return stats; }

bool mpi_built_in() {
#ifdef LAMINA_HAVE_MPI
  return true;
#else
  return false;
#endif
}

bool started_by_mpirun() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE"})
    if (std::getenv(name)) return true;
  return false;
}

Communicator Communicator::world() {
  Communicator c;
#ifdef LAMINA_HAVE_MPI
  int on = 0;
  MPI_Initialized(&on);
  if (!on) return c;
  c.world_ = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &c.rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &c.size_);
#endif
  return c;
}

double Communicator::min(double value) const {
  min(std::span<double>(&value, 1));
  return value;
}
double Communicator::max(double value) const {
  max(std::span<double>(&value, 1));
  return value;
}
double Communicator::sum(double value) const {
  sum(std::span<double>(&value, 1));
  return value;
}

std::uint64_t Communicator::sum(std::uint64_t value) const {
#ifdef LAMINA_HAVE_MPI
  if (distributed()) {
    const Timed timed(sizeof value);
    check(MPI_Allreduce(MPI_IN_PLACE, &value, 1, MPI_UINT64_T, MPI_SUM, handle(world_)),
          "MPI_Allreduce");
  }
#endif
  return value;
}

#ifdef LAMINA_HAVE_MPI
#define LAMINA_REDUCE(OP)                                                                         \
  if (distributed() && !values.empty())                                                           \
    check(MPI_Allreduce(MPI_IN_PLACE, values.data(), static_cast<int>(values.size()), MPI_DOUBLE, \
                        OP, handle(world_)),                                                      \
          "MPI_Allreduce");
#else
#define LAMINA_REDUCE(OP) (void)values;
#endif
void Communicator::min(std::span<double> values) const { LAMINA_REDUCE(MPI_MIN) }
void Communicator::max(std::span<double> values) const { LAMINA_REDUCE(MPI_MAX) }
#undef LAMINA_REDUCE

void Communicator::sum(std::span<double> values) const {
  // Not MPI_Allreduce's sum: its algorithm may add the ranks' parts in
  // another order on each rank, and a rank whose energy or projectile speed
  // differs in the last bit could decide otherwise at a threshold and leave
  // the others waiting. Every rank adds every rank's parts in rank order:
  // the same bits everywhere, and the same for a fixed rank count whatever
  // MPI's algorithm (the sums are a few numbers: latency, not bandwidth).
  if (!distributed() || values.empty()) return;
  const std::vector<std::byte> all = all_gather(std::as_bytes(values));
  const std::size_t n = values.size();
  std::vector<double> parts(all.size() / sizeof(double));
  std::memcpy(parts.data(), all.data(), all.size());
  for (std::size_t k = 0; k < n; ++k) {
    double total = 0.0;
    for (std::size_t r = 0; r < static_cast<std::size_t>(size_); ++r) total += parts[r * n + k];
    values[k] = total;
  }
}

bool Communicator::any(bool value) const {
#ifdef LAMINA_HAVE_MPI
  if (distributed()) {
    const Timed timed(sizeof(int));
    int v = value ? 1 : 0;
    check(MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_INT, MPI_LOR, handle(world_)), "MPI_Allreduce");
    return v != 0;
  }
#endif
  return value;
}

std::vector<std::byte> Communicator::all_gather(std::span<const std::byte> mine) const {
#ifdef LAMINA_HAVE_MPI
  if (distributed()) {
    const Timed timed(mine.size());
    const Pieces p = piece_sizes(mine.size(), handle(world_), size_, false);
    std::vector<std::byte> all(static_cast<std::size_t>(p.offsets.back()));
    check(MPI_Allgatherv(mine.data(), p.count, MPI_BYTE, all.data(), p.counts.data(),
                         p.offsets.data(), MPI_BYTE, handle(world_)),
          "MPI_Allgatherv");
    return all;
  }
#endif
  return {mine.begin(), mine.end()};
}

std::vector<std::byte> Communicator::gather_to_root(std::span<const std::byte> mine) const {
#ifdef LAMINA_HAVE_MPI
  if (distributed()) {
    const Timed timed(mine.size());
    const Pieces p = piece_sizes(mine.size(), handle(world_), size_, true);
    std::vector<std::byte> all(root() ? static_cast<std::size_t>(p.offsets.back()) : 0);
    check(MPI_Gatherv(mine.data(), p.count, MPI_BYTE, all.data(), p.counts.data(), p.offsets.data(),
                      MPI_BYTE, 0, handle(world_)),
          "MPI_Gatherv");
    return all;
  }
#endif
  return {mine.begin(), mine.end()};
}

std::vector<std::vector<std::byte>> Communicator::all_to_all(
    const std::vector<std::vector<std::byte>>& send) const {
  std::vector<std::vector<std::byte>> recv(static_cast<std::size_t>(size_));
#ifdef LAMINA_HAVE_MPI
  if (distributed()) {
    const auto n = static_cast<std::size_t>(size_);
    std::vector<int> scount(n, 0), rcount(n, 0);
    std::size_t bytes = 0;
    for (std::size_t r = 0; r < n && r < send.size(); ++r) {
      scount[r] = static_cast<int>(send[r].size());
      if (r != static_cast<std::size_t>(rank_)) bytes += send[r].size();
    }
    const Timed timed(bytes);
    check(MPI_Alltoall(scount.data(), 1, MPI_INT, rcount.data(), 1, MPI_INT, handle(world_)),
          "MPI_Alltoall");
    std::vector<MPI_Request> requests;
    for (std::size_t r = 0; r < n; ++r) {
      recv[r].resize(static_cast<std::size_t>(rcount[r]));
      if (rcount[r] == 0 || r == static_cast<std::size_t>(rank_)) continue;
      check(MPI_Irecv(recv[r].data(), rcount[r], MPI_BYTE, static_cast<int>(r), 7, handle(world_),
                      &requests.emplace_back()),
            "MPI_Irecv");
    }
    for (std::size_t r = 0; r < n; ++r) {
      if (scount[r] == 0 || r == static_cast<std::size_t>(rank_)) continue;
      check(MPI_Isend(send[r].data(), scount[r], MPI_BYTE, static_cast<int>(r), 7, handle(world_),
                      &requests.emplace_back()),
            "MPI_Isend");
    }
    if (static_cast<std::size_t>(rank_) < send.size())
      recv[static_cast<std::size_t>(rank_)] = send[static_cast<std::size_t>(rank_)];
    check(MPI_Waitall(static_cast<int>(requests.size()), requests.data(), MPI_STATUSES_IGNORE),
          "MPI_Waitall");
    return recv;
  }
#endif
  if (!send.empty()) recv[0] = send[0];
  return recv;
}

struct PendingExchange::Requests {
#ifdef LAMINA_HAVE_MPI
  std::vector<MPI_Request> pending;
#endif
};

PendingExchange::PendingExchange() = default;
PendingExchange::PendingExchange(PendingExchange&&) noexcept = default;
PendingExchange& PendingExchange::operator=(PendingExchange&& other) noexcept {
  if (this != &other) {
    if (active()) {
      try {
        wait();
      } catch (...) {  // (an MPI failure ends the run: MPI_ERRORS_ARE_FATAL)
      }
    }
    requests_ = std::move(other.requests_);
  }
  return *this;
}

PendingExchange::~PendingExchange() {
  if (!active()) return;
  try {
    wait();
  } catch (...) {  // (as above: a destructor must not throw)
  }
}

bool PendingExchange::active() const {
#ifdef LAMINA_HAVE_MPI
  return requests_ && !requests_->pending.empty();
#else
  return false;
#endif
}

bool PendingExchange::test() {
#ifdef LAMINA_HAVE_MPI
  if (!active()) return true;
  const Timed timed(0);
  int done = 0;
  auto& r = requests_->pending;
  // (Completed requests become MPI_REQUEST_NULL, which a later Testall or
  // Waitall passes over: the exchange stays active until wait().)
  check(MPI_Testall(static_cast<int>(r.size()), r.data(), &done, MPI_STATUSES_IGNORE),
        "MPI_Testall");
  return done != 0;
#else
  return true;
#endif
}

void PendingExchange::wait() {
#ifdef LAMINA_HAVE_MPI
  if (!active()) return;
  const Timed timed(0);
  auto& r = requests_->pending;
  check(MPI_Waitall(static_cast<int>(r.size()), r.data(), MPI_STATUSES_IGNORE), "MPI_Waitall");
  r.clear();
#endif
}

PendingExchange Communicator::start_exchange(const std::vector<int>& to,
                                             const std::vector<std::span<const std::byte>>& send,
                                             const std::vector<int>& from,
                                             const std::vector<std::span<std::byte>>& recv) const {
  PendingExchange exchange;
#ifdef LAMINA_HAVE_MPI
  if (distributed()) {
    std::size_t bytes = 0;
    for (const auto& b : send) bytes += b.size();
    const Timed timed(bytes);
    exchange.requests_ = std::make_unique<PendingExchange::Requests>();
    auto& requests = exchange.requests_->pending;
    requests.reserve(to.size() + from.size());
    for (std::size_t k = 0; k < from.size(); ++k)
      check(MPI_Irecv(recv[k].data(), static_cast<int>(recv[k].size()), MPI_BYTE, from[k], 11,
                      handle(world_), &requests.emplace_back()),
            "MPI_Irecv");
    for (std::size_t k = 0; k < to.size(); ++k)
      check(MPI_Isend(send[k].data(), static_cast<int>(send[k].size()), MPI_BYTE, to[k], 11,
                      handle(world_), &requests.emplace_back()),
            "MPI_Isend");
    return exchange;
  }
#endif
  // Alone there is no other rank to send to or hear from (a Domain exists
  // only on several ranks).
  (void)to;
  (void)send;
  (void)from;
  (void)recv;
  return exchange;
}

void Communicator::exchange(const std::vector<int>& to,
                            const std::vector<std::span<const std::byte>>& send,
                            const std::vector<int>& from,
                            const std::vector<std::span<std::byte>>& recv) const {
  start_exchange(to, send, from, recv).wait();
}

void Communicator::broadcast(std::string& text, int root) const {
#ifdef LAMINA_HAVE_MPI
  if (distributed()) {
    const Timed timed(rank_ == root ? text.size() : 0);
    auto length = static_cast<std::uint64_t>(text.size());
    check(MPI_Bcast(&length, 1, MPI_UINT64_T, root, handle(world_)), "MPI_Bcast");
    text.resize(length);
    check(MPI_Bcast(text.data(), static_cast<int>(length), MPI_CHAR, root, handle(world_)),
          "MPI_Bcast");
  }
#endif
  (void)text;
  (void)root;
}

std::optional<std::string> Communicator::first_message(
    const std::optional<std::string>& mine) const {
  if (!distributed()) return mine;
  const double first = min(mine ? static_cast<double>(rank_) : static_cast<double>(size_));
  if (first >= size_) return std::nullopt;
  std::string text = mine ? *mine : std::string();
  broadcast(text, static_cast<int>(first));
  return text;
}

void Communicator::barrier() const {
#ifdef LAMINA_HAVE_MPI
  if (distributed()) {
    const Timed timed(0);
    check(MPI_Barrier(handle(world_)), "MPI_Barrier");
  }
#endif
}

ParallelSession::ParallelSession(int& argc, char**& argv) {
#ifdef LAMINA_HAVE_MPI
  if (started_by_mpirun()) {
    int provided = 0;
    // OpenMP threads inside each rank; only the main thread calls MPI.
    MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
    initialised_here() = true;
  }
#endif
  (void)argc;
  (void)argv;
}

ParallelSession::~ParallelSession() {
#ifdef LAMINA_HAVE_MPI
  if (initialised_here()) MPI_Finalize();
#endif
}

void ParallelSession::abort(int code) {
#ifdef LAMINA_HAVE_MPI
  if (initialised_here()) MPI_Abort(MPI_COMM_WORLD, code);
#endif
  std::exit(code);
}

}  // namespace lamina
