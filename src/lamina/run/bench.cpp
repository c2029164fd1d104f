#include "lamina/run/bench.hpp"

#include <fmt/format.h>
#include <omp.h>
#include <sys/resource.h>

#include <malloc.h>
#include <unistd.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "lamina/core/error.hpp"
#include "lamina/io/background_writer.hpp"
#include "lamina/io/vtk_writer.hpp"
#include "lamina/run/particle_frames.hpp"
#include "lamina/setup/case_reader.hpp"
#include "lamina/setup/model.hpp"

namespace lamina {
namespace {

/// A benchmark case: a case file of cases/ with the overrides that make it
/// the fixed problem docs/performance.md describes.
struct BenchCase {
  std::string name;
  std::string file;                    ///< under LAMINA_SOURCE_DIR/cases
  std::vector<std::string> overrides;  ///< --set style
  long default_steps;
};

const std::vector<BenchCase>& bench_cases() {
  // All start at first contact (gap 0, the cases' default) and write no files;
  // the output phase is the per-step diagnostics plus one VTK frame per
  // output interval into a scratch folder, as a run does.
  static const std::vector<BenchCase> cases = {
      // The paper's reference case (docs/physics.md 1): 0.089 mm, 184,246 particles.
      {"paper", "paper-600.toml", {}, 100},
      {"paper-coarse", "paper-coarse-600.toml", {}, 300},
      // The comparison case for other codes (docs/performance.md): the whole 9 x 9 x 1.6 mm
      // isotropic plate at 0.178 mm, about 22,800 particles.
      {"iso-plate",
       "iso-plate-600.toml",
       {"model.spacing=\"0.178 mm\"", "model.symmetry=\"full\""},
       600},
  };
  return cases;
}

// Each case's own peak memory, not the largest of the cases run before it in
// this process: the freed heap they kept (keep_freed_memory in app/main.cpp)
// is handed back and the kernel's high-water mark reset (writing 5 to
// /proc/self/clear_refs, Linux 4.0 on) before a case starts.
void reset_peak_rss() {
  ::malloc_trim(0);
  std::ofstream("/proc/self/clear_refs") << "5";
}

double peak_rss_mb() {
  // VmHWM, which reset_peak_rss() resets (ru_maxrss is never reset), in kB.
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);)
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

nlohmann::ordered_json run_case(const BenchCase& bc, const BenchOptions& options, int threads) {
  const std::filesystem::path file = std::filesystem::path(LAMINA_SOURCE_DIR) / "cases" / bc.file;
  std::vector<std::string> overrides = bc.overrides;
  overrides.insert(overrides.end(), options.sets.begin(), options.sets.end());
  const Case c = read_case(file, overrides);
  const long steps_wanted = options.steps;
  const long steps = steps_wanted > 0 ? steps_wanted : bc.default_steps;

  reset_peak_rss();
  const auto setup0 = std::chrono::steady_clock::now();
  Model model = build_model(c);
  Solver solver(std::move(model.setup), std::move(model.store));
  model.store = ParticleStore{};  // the solver holds its own copy
  const double setup_seconds = seconds_since(setup0);

  const std::filesystem::path scratch = std::filesystem::temp_directory_path() /
                                        fmt::format("lamina-bench-{}-{}", ::getpid(), bc.name);
  std::filesystem::create_directories(scratch);
  double output = 0.0, dt_sum = 0.0;
  BackgroundWriter frames;
  double next_output = c.run.output_interval;
  const auto t0 = std::chrono::steady_clock::now();
  for (long k = 0; k < steps; ++k) {
    dt_sum += solver.step();
    const double o0 = omp_get_wtime();
    const Diagnostics d = solver.diagnostics();  // the run's per-step energy check
    (void)d;
    if (solver.time() >= next_output) {
      // As a run writes them: from the particles here, committed on the
      // writer's thread.
      frames.wait();
      frames.submit_commit(
          write_particle_frame(scratch / "frame.vtu", solver.particles(), solver.time()));
      next_output += c.run.output_interval;
    }
    output += omp_get_wtime() - o0;
  }
  const double o0 = omp_get_wtime();
  frames.wait();
  output += omp_get_wtime() - o0;
  const double wall = seconds_since(t0);
  std::filesystem::remove_all(scratch);

  const auto& p = solver.particles();
  const auto& lists = solver.neighbours();
  const double n = static_cast<double>(p.owned());
  const double per_step = wall / static_cast<double>(steps);
  const double mean_dt = dt_sum / static_cast<double>(steps);
  const PhaseTimes& ph = solver.phase_times();
  const double s = static_cast<double>(steps);

  nlohmann::ordered_json j;
  j["case"] = bc.name;
  if (!options.sets.empty()) j["overrides"] = options.sets;
  j["spacing_m"] = c.model.spacing;
  j["particles"] = p.owned();
  j["neighbours"] = lists.body.mean_neighbours();
  j["steps"] = steps;
  j["wall_seconds"] = wall;
  j["particle_steps_per_second"] = n * s / wall;
  j["pairs_per_second"] = n * lists.body.mean_neighbours() * s / wall;
  j["threads"] = threads;
  j["peak_rss_mb"] = peak_rss_mb();
  // The solver's own data, and the process's peak while the case ran (the
  // memory per particle of docs/performance.md): libraries, rebuild and output transients
  // too.
  j["bytes_per_particle"] = static_cast<double>(solver.bytes()) / n;
  j["peak_bytes_per_particle"] = j["peak_rss_mb"].get<double>() * 1048576.0 / n;
  j["phases"] = {{"neighbours", ph.neighbours / s},   {"gradient", ph.gradient / s},
                 {"material", ph.material / s},       {"forces", ph.forces / s},
                 {"integration", ph.integration / s}, {"output", output / s}};
  j["neighbour_rebuilds"] = solver.neighbour_rebuilds() - 1;  // not counting the first
  j["setup_seconds"] = setup_seconds;
  j["mean_dt"] = mean_dt;
  j["projected_wall_seconds"] = setup_seconds + per_step * std::ceil(c.run.end_time / mean_dt);
  return j;
}

}  // namespace

const std::vector<std::string>& bench_case_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const auto& c : bench_cases()) out.push_back(c.name);
    return out;
  }();
  return names;
}

namespace {

void print_row(const std::string& label, const nlohmann::ordered_json& j, int threads) {
  const auto& ph = j["phases"];
  std::printf(
      "%-19s %9zu %6.1f %6ld %9.2f %11.3g %9.3g %6d %8.0f %7.0f %7.0f  %.2e %.2e %.2e %.2e %.2e "
      "%.2e | %.0f\n",
      label.c_str(), j["particles"].get<std::size_t>(), j["neighbours"].get<double>(),
      j["steps"].get<long>(), j["wall_seconds"].get<double>(),
      j["particle_steps_per_second"].get<double>(), j["pairs_per_second"].get<double>(), threads,
      j["peak_rss_mb"].get<double>(), j["bytes_per_particle"].get<double>(),
      j["peak_bytes_per_particle"].get<double>(), ph["neighbours"].get<double>(),
      ph["gradient"].get<double>(), ph["material"].get<double>(), ph["forces"].get<double>(),
      ph["integration"].get<double>(), ph["output"].get<double>(),
      j["projected_wall_seconds"].get<double>());
}

/// The median of runs by wall time (the lower of the middle two for an even
/// count): one run's line whole, so that its figures stay consistent with
/// each other, with the range of the wall times beside it.
nlohmann::ordered_json median_run(const std::vector<nlohmann::ordered_json>& runs) {
  std::vector<std::size_t> order(runs.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return runs[a]["wall_seconds"].get<double>() < runs[b]["wall_seconds"].get<double>();
  });
  auto median = runs[order[(order.size() - 1) / 2]];
  median["statistic"] = "median";
  median["runs"] = runs.size();
  median["wall_seconds_range"] = {runs[order.front()]["wall_seconds"],
                                  runs[order.back()]["wall_seconds"]};
  return median;
}

}  // namespace

void run_bench(const BenchOptions& options) {
  std::vector<int> counts = options.threads;
  if (counts.empty()) counts = {omp_get_max_threads()};
  for (std::size_t a = 0; a < counts.size(); ++a)
    for (std::size_t b = a + 1; b < counts.size(); ++b)
      if (counts[a] == counts[b])
        throw InputError(
            fmt::format("lamina bench: --threads lists {} twice; give each count once", counts[a]));
  std::vector<std::string> names = options.cases;
  if (names.empty()) names = {"iso-plate", "paper-coarse"};
  if (!options.json)
    std::printf("%-19s %9s %6s %6s %9s %11s %9s %6s %8s %7s %7s  %s\n", "case", "particles",
                "neigh", "steps", "wall_s", "p-steps/s", "pairs/s", "thr", "rss_MB", "B/part",
                "peakB/p", "s/step: neigh grad mat force integ out | projected s");
  const int repeat = std::max(options.repeat, 1);
  for (const auto& name : names) {
    const auto it = std::find_if(bench_cases().begin(), bench_cases().end(),
                                 [&](const BenchCase& c) { return c.name == name; });
    if (it == bench_cases().end())
      throw InputError(fmt::format("lamina bench: unknown case \"{}\"", name));
    // runs[c]: the runs with counts[c] threads. The counts take turns within
    // each round, so that a change in the machine's speed over the rounds
    // falls on all of them alike.
    std::vector<std::vector<nlohmann::ordered_json>> runs(counts.size());
    for (int r = 1; r <= repeat; ++r) {
      for (std::size_t c = 0; c < counts.size(); ++c) {
        omp_set_num_threads(counts[c]);
        auto j = run_case(*it, options, counts[c]);
        if (repeat > 1) j["run"] = r;
        if (options.json)
          std::printf("%s\n", j.dump().c_str());
        else
          print_row(repeat > 1 ? fmt::format("{} #{}", name, r) : name, j, counts[c]);
        std::fflush(stdout);
        runs[c].push_back(std::move(j));
      }
    }
    std::vector<double> median_wall(counts.size());
    for (std::size_t c = 0; c < counts.size(); ++c) {
      median_wall[c] = runs[c].front()["wall_seconds"].get<double>();
      if (repeat == 1) continue;
      const auto median = median_run(runs[c]);
      median_wall[c] = median["wall_seconds"].get<double>();
      if (options.json)
        std::printf("%s\n", median.dump().c_str());
      else
        print_row(fmt::format("{} median", name), median, counts[c]);
      std::fflush(stdout);
    }
    // Each count's speedup over the first: of the median runs, and of the
    // runs of each round (which ran next to each other).
    for (std::size_t c = 1; c < counts.size(); ++c) {
      const double speedup = median_wall[0] / median_wall[c];
      std::vector<double> rounds;
      rounds.reserve(static_cast<std::size_t>(repeat));
      for (int r = 0; r < repeat; ++r)
        rounds.push_back(runs[0][static_cast<std::size_t>(r)]["wall_seconds"].get<double>() /
                         runs[c][static_cast<std::size_t>(r)]["wall_seconds"].get<double>());
      const double efficiency = speedup * counts[0] / counts[c];
      if (options.json) {
        nlohmann::ordered_json j;
        j["case"] = name;
        j["statistic"] = "speedup";
        j["threads"] = counts[c];
        j["baseline_threads"] = counts[0];
        j["runs"] = repeat;
        j["speedup"] = speedup;
        j["round_speedups"] = rounds;
        j["efficiency"] = efficiency;
        std::printf("%s\n", j.dump().c_str());
      } else {
        std::string each;
        for (double x : rounds) each += fmt::format(" {:.2f}", x);
        std::printf(
            "%s\n",
            fmt::format("{} speedup, {} threads over {}: {:.2f} x ({}: {:.3g} / {:.3g} s), "
                        "efficiency {:.0f} %; by round:{}",
                        name, counts[c], counts[0], speedup, repeat > 1 ? "median runs" : "runs",
                        median_wall[0], median_wall[c], 100.0 * efficiency, each)
                .c_str());
      }
      std::fflush(stdout);
    }
  }
}

}  // namespace lamina
