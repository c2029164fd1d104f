// lamina_host_check: how much arithmetic this machine gives one thread and
// N threads at once, to tell before a benchmark whether the threads will have
// cores of their own (docs/performance.md, "the host's states").
//
// The kernel is twelve independent chains of 8-lane multiply-adds, no memory
// traffic: enough in flight to fill a core's floating-point pipes, so that two
// hardware threads of one core share them (about 1.1-1.2 times one thread
// between them) while two cores double the rate. It prints, for three
// rounds, one thread's time for a fixed amount of work, the time of N
// threads each doing the same work, and N x the first over the second. On a
// shared virtual machine read both: the ratio falls when the host puts the
// vCPUs on one core, and one thread's time rises when other work shares its
// core. Then, from 400 short rounds, how often one thread was held back;
// the round trip of a cache line between threads 0 and 1; and how much
// longer random reads from 16 MB take on N threads at once than on one.
//
//   lamina_host_check        2 threads
//   lamina_host_check 4      4 threads
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <thread>
#include <utility>
#include <vector>

namespace {

using Lanes = double __attribute__((vector_size(64)));

double chains(long iterations) {
  constexpr int n = 12;
  Lanes a[n];
  const Lanes m = Lanes{} + 0.999999, c = Lanes{} + 1e-7;
  for (int k = 0; k < n; ++k) a[k] = Lanes{} + (1.0 + k);
  for (long i = 0; i < iterations; ++i) {
#pragma GCC unroll 12
    for (int k = 0; k < n; ++k) a[k] = a[k] * m + c;
  }
  double sum = 0.0;
  for (int k = 0; k < n; ++k)
    for (int l = 0; l < 8; ++l) sum += a[k][l];
  return sum;
}

constexpr long round_trips = 100'000;

/// Threads 0 and 1 hand a cache line back and forth: the median of five
/// sets, in ns a round trip. How far apart the two cores are (one shared
/// L3, or a fabric between them), and, when far more than usual, that the
/// host runs the two vCPUs in turns. (A waiting thread yields after a while,
/// so that two threads on one CPU still finish.)
double round_trip_ns() {
  alignas(64) std::atomic<long> ball{0};
  auto wait_for = [&](long value) {
    for (int spin = 0; ball.load(std::memory_order_acquire) != value; ++spin)
      if (spin > 10'000) std::this_thread::yield();
  };
  std::vector<double> sets;
  for (int set = 0; set < 5; ++set) {
    ball.store(0);
    double seconds = 0.0;
#pragma omp parallel num_threads(2)
    {
      if (omp_get_thread_num() == 0) {
        const double t0 = omp_get_wtime();
        for (long k = 0; k < round_trips; ++k) {
          ball.store(2 * k + 1, std::memory_order_release);
          wait_for(2 * k + 2);
        }
        seconds = omp_get_wtime() - t0;
      } else if (omp_get_thread_num() == 1) {
        for (long k = 0; k < round_trips; ++k) {
          wait_for(2 * k + 1);
          ball.store(2 * k + 2, std::memory_order_release);
        }
      }
    }
    sets.push_back(seconds / round_trips * 1e9);
  }
  std::sort(sets.begin(), sets.end());
  return sets[2];
}

/// Independent random reads from a 16 MB array, on one thread and then on
/// each of N threads from an array of its own: the time of one thread and
/// of the slowest of N. Where the threads share a cache that holds one such
/// array but not N of them (or share its bandwidth), the reads take longer
/// on N threads. (N arrays of 16 MB: mind it for large N.)
std::pair<double, double> random_reads(int threads) {
  constexpr std::size_t doubles = std::size_t{16} << 17;  // 16 MB
  constexpr std::size_t reads = std::size_t{1} << 25;
  auto read = [&](std::vector<double>& a, std::uint64_t seed) {
    // A linear congruential walk: the addresses depend on nothing loaded,
    // so many reads are in flight at once.
    double sum = 0.0;
    std::uint64_t x = seed;
    for (std::size_t k = 0; k < reads; ++k) {
      x = x * 6364136223846793005ull + 1442695040888963407ull;
      sum += a[(x >> 33) % doubles];
    }
    return sum;
  };
  std::vector<std::vector<double>> arrays(static_cast<std::size_t>(threads));
  double alone = 0.0, together = 0.0, sink = 0.0;
#pragma omp parallel num_threads(threads) reduction(+ : sink)
  {
    auto& a = arrays[static_cast<std::size_t>(omp_get_thread_num())];
    a.assign(doubles, 1.0);  // each thread's array in its own first touch
#pragma omp barrier
#pragma omp master
    {
      const double t0 = omp_get_wtime();
      sink += read(a, 1);
      alone = omp_get_wtime() - t0;
    }
#pragma omp barrier
    const double t0 = omp_get_wtime();
    sink += read(a, 2 + static_cast<std::uint64_t>(omp_get_thread_num()));
    const double spent = omp_get_wtime() - t0;
#pragma omp critical
    together = std::max(together, spent);
  }
  if (sink < 0.0) std::printf("%g\n", sink);  // keep the reads
  return {alone, together};
}

}  // namespace

int main(int argc, char** argv) {
  int threads = 2;
  if (argc > 2) {
    std::fprintf(stderr, "usage: lamina_host_check [threads]\n");
    return 2;
  }
  if (argc == 2) {
    char* end = nullptr;
    const long t = std::strtol(argv[1], &end, 10);
    if (end == argv[1] || *end != '\0' || t < 1 || t > 4096) {
      std::fprintf(stderr,
                   "lamina_host_check: threads must be a whole number from 1 to 4096, not \"%s\"\n",
                   argv[1]);
      return 2;
    }
    threads = static_cast<int>(t);
  }
  // Every figure below compares N threads with one: refuse to print them
  // for fewer (OMP_THREAD_LIMIT, a nested or dynamic team).
  int team = 0;
#pragma omp parallel num_threads(threads)
  {
#pragma omp master
    team = omp_get_num_threads();
  }
  if (team != threads) {
    std::fprintf(stderr,
                 "lamina_host_check: OpenMP gives a team of %d, not the %d threads asked for "
                 "(OMP_THREAD_LIMIT?)\n",
                 team, threads);
    return 2;
  }
  volatile double sink = 0.0;
  // A fixed amount of work, not a fixed time, so that one thread's time can
  // be set beside other runs on the same machine: about half a second on one
  // core of the machine docs/performance.md describes (0.18 s per 10^8
  // iterations, the chains in registers and the pipes full), long enough to
  // see a state of the host rather than one of its short free windows.
  constexpr long iterations = 300'000'000;
  // Start the thread pool before the first timed round.
#pragma omp parallel num_threads(threads)
  sink = sink + 0.0;
  for (int round = 1; round <= 3; ++round) {
    double t0 = omp_get_wtime();
    sink = sink + chains(iterations);
    const double one = omp_get_wtime() - t0;
    double s = 0.0;
    t0 = omp_get_wtime();
#pragma omp parallel num_threads(threads) reduction(+ : s)
    s += chains(iterations);
    const double all = omp_get_wtime() - t0;
    sink = sink + s;
    std::printf(
        "round %d: one thread %.3f s; %d thread%s, the same work each, %.3f s: %.2f cores' worth\n",
        round, one, threads, threads == 1 ? "" : "s", all, threads * one / all);
    std::fflush(stdout);
  }
  if (threads > 1) {
    // Short rounds, about a millisecond of the same work on every thread,
    // each thread's time from the round's start to its own end: where the
    // host holds a vCPU back for a while (it runs another guest's work on
    // that core), one thread takes several times as long as another in some
    // rounds, and every static share of a step's work waits for it. The
    // cores' worth above averages such stalls away; this counts them.
    constexpr int rounds = 400;
    constexpr long short_iterations = 500'000;
    std::vector<double> ratio(rounds);
    std::vector<double> spent(static_cast<std::size_t>(threads));
    for (int r = 0; r < rounds; ++r) {
      double s = 0.0;
      const double t0 = omp_get_wtime();
#pragma omp parallel num_threads(threads) reduction(+ : s)
      {
        s += chains(short_iterations);
        spent[static_cast<std::size_t>(omp_get_thread_num())] = omp_get_wtime() - t0;
      }
      sink = sink + s;
      const auto [lo, hi] = std::minmax_element(spent.begin(), spent.end());
      ratio[static_cast<std::size_t>(r)] = *hi / *lo;
    }
    const long held = std::count_if(ratio.begin(), ratio.end(), [](double x) { return x >= 2.0; });
    std::sort(ratio.begin(), ratio.end());
    std::printf(
        "short rounds: in %ld of %d (%.0f %%) one thread took twice as long as another or more for "
        "the same "
        "work; slowest over fastest: median %.2f, 9 rounds in 10 below %.2f\n",
        held, rounds, 100.0 * static_cast<double>(held) / rounds, ratio[rounds / 2],
        ratio[rounds * 9 / 10]);
    std::fflush(stdout);
    std::printf(
        "cache line between threads 0 and 1: %.0f ns a round trip (median of 5 sets of %ld)\n",
        round_trip_ns(), round_trips);
    std::fflush(stdout);
    const auto [alone, together] = random_reads(threads);
    std::printf(
        "random reads from 16 MB: one thread %.3f s; %d threads, each its own array, %.3f s: %.2f "
        "times as "
        "long\n",
        alone, threads, together, together / alone);
  }
  return 0;
}
