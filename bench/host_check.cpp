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
// core. Then, from 400 short rounds, how often one thread was held back.
//
//   lamina_host_check        2 threads
//   lamina_host_check 4      4 threads
#include <omp.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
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
      std::fprintf(stderr, "lamina_host_check: threads must be a whole number from 1 to 4096, not \"%s\"\n",
                   argv[1]);
      return 2;
    }
    threads = static_cast<int>(t);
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
    std::printf("round %d: one thread %.3f s; %d thread%s, the same work each, %.3f s: %.2f cores' worth\n", round,
                one, threads, threads == 1 ? "" : "s", all, threads * one / all);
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
    std::printf("short rounds: in %ld of %d (%.0f %%) one thread took twice as long as another or more for the same "
                "work; slowest over fastest: median %.2f, 9 rounds in 10 below %.2f\n",
                held, rounds, 100.0 * static_cast<double>(held) / rounds, ratio[rounds / 2], ratio[rounds * 9 / 10]);
  }
  return 0;
}
