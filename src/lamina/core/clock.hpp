#pragma once
/// Wall-clock time for the figures lamina reports about itself (run and bench
/// timings, the MPI communication tally): one definition, on the steady clock.
#include <chrono>

namespace lamina {

/// Seconds of the steady clock since `t0`.
inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace lamina
