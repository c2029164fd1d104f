#include "lamina/app/bench.hpp"

#include "lamina/core/error.hpp"

namespace lamina {

const std::vector<std::string>& bench_case_names() {
  static const std::vector<std::string> names = {"paper", "paper-coarse", "iso-plate"};
  return names;
}

void run_bench(const BenchOptions&) { throw InputError("lamina bench: not built yet"); }

}  // namespace lamina
