#include "lamina/run/bench.hpp"

#include <fmt/format.h>
#include <omp.h>
#include <sys/resource.h>

#include <malloc.h>
#include <unistd.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "lamina/core/clock.hpp"
#include "lamina/core/error.hpp"
#include "lamina/io/background_writer.hpp"
#include "lamina/io/vtk_writer.hpp"
#include "lamina/parallel/communicator.hpp"
#include "lamina/run/install_paths.hpp"
#include "lamina/run/particle_frames.hpp"
#include "lamina/run/simulation.hpp"
#include "lamina/setup/case_reader.hpp"
#include "lamina/setup/model.hpp"

namespace lamina {
namespace {

/// A benchmark case: a case file of cases/ with the overrides that make it
/// the fixed problem docs/performance.md describes.
struct BenchCase {
  std::string name;
  std::string file;                    ///< under cases_directory() (run/install_paths.hpp)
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

/// The machine a line was measured on: the CPU's model and what it offers,
/// and the vector width this build was compiled for (so that a figure says
/// whether it came from the AVX-512 loops or from narrower ones).
struct HostInfo {
  std::string cpu_model = "unknown";  ///< /proc/cpuinfo "model name"
  bool cpu_avx512 = false;            ///< the CPU has AVX-512F (cpuinfo flags)
  std::string simd;                   ///< the widest set the build targets
  int simd_bits = 0;
};

const HostInfo& host_info() {
  static const HostInfo info = [] {
    HostInfo h;
#if defined(__AVX512F__)
    h.simd = "avx512";
    h.simd_bits = 512;
#elif defined(__AVX2__)
    h.simd = "avx2";
    h.simd_bits = 256;
#elif defined(__ARM_NEON)
    h.simd = "neon";
    h.simd_bits = 128;
#elif defined(__SSE2__)
    h.simd = "sse2";
    h.simd_bits = 128;
#else
    h.simd = "scalar";
    h.simd_bits = 64;
#endif
    std::ifstream cpuinfo("/proc/cpuinfo");
    bool have_model = false, have_flags = false;
    for (std::string line; (!have_model || !have_flags) && std::getline(cpuinfo, line);) {
      const auto colon = line.find(':');
      if (colon == std::string::npos) continue;
      std::string key = line.substr(0, colon);
      key.erase(key.find_last_not_of(" \t") + 1);
      const std::string value = line.substr(std::min(line.size(), colon + 2));
      if (key == "model name" && !have_model) {
        h.cpu_model = value.empty() ? "unknown" : value;
        have_model = true;
      } else if (key == "flags" && !have_flags) {
        h.cpu_avx512 = (" " + value + " ").find(" avx512f ") != std::string::npos;
        have_flags = true;
      }
    }
    return h;
  }();
  return info;
}

void add_host(nlohmann::ordered_json& j) {
  const HostInfo& h = host_info();
  j["cpu_model"] = h.cpu_model;
  j["cpu_avx512"] = h.cpu_avx512;
  j["simd"] = h.simd;
  j["simd_bits"] = h.simd_bits;
}

/// Pairs of the body list within the kernel support, r < support h_ij with
/// h_ij = (h_i + h_j) / 2 (the list's own cutoff less its skin,
/// neighbours/neighbour_list.cpp), counted as a full list counts them (as
/// NeighbourList::full_entries does): an owned-owned pair of a half list
/// twice, a pair with a ghost once. These are the pairs whose kernel is not
/// zero, the figure other codes' "neighbours" mean.
double kernel_entries(const ParticleStore& s, const NeighbourList& list, double support) {
  const std::size_t owned = s.owned();
  const long rows = static_cast<long>(list.offset.size()) - 1;
  std::size_t total = 0;
#pragma omp parallel for reduction(+ : total) schedule(static)
  for (long r = 0; r < rows; ++r) {
    const auto i = static_cast<std::size_t>(r);
    for (std::uint32_t k = list.offset[i]; k < list.offset[i + 1]; ++k) {
      const std::size_t j = list.index[k];
      const double cut = support * 0.5 * (s.smoothing[i] + s.smoothing[j]);
      const Vec3 d = s.position[i] - s.position[j];
      if (dot(d, d) < cut * cut) total += (list.half && j < owned) ? 2 : 1;
    }
  }
  return static_cast<double>(total);
}

/// The kernel pairs of every step, and the time their counting took (kept
/// out of the wall time the figures are of).
struct PairTally {
  double kernel_entries = 0.0;
  double seconds = 0.0;
  void count(const Solver& solver) {
    const double t0 = omp_get_wtime();
    kernel_entries += lamina::kernel_entries(solver.particles(), solver.neighbours().body,
                                             solver.neighbour_criteria().support);
    seconds += omp_get_wtime() - t0;
  }
};

void add_kernel_pairs(nlohmann::ordered_json& j, const PairTally& tally, double n, double steps,
                      double wall) {
  j["kernel_neighbours"] = tally.kernel_entries / (n * steps);
  j["kernel_pairs_per_second"] = tally.kernel_entries / wall;
  j["pair_count_seconds"] = tally.seconds;
}

/// --steps all: the case as `lamina run` runs it, to its end time with every
/// output, timed from the call (the model's setup included) to its return.
nlohmann::ordered_json run_whole_case(const BenchCase& bc, const std::filesystem::path& file,
                                      const Case& c, const BenchOptions& options, int threads) {
  const bool scratch = options.out.empty();
  // (One folder for every rank of a distributed run: rank 0's name.)
  std::string folder = fmt::format("lamina-bench-{}-{}-run", ::getpid(), bc.name);
  Communicator::world().broadcast(folder);
  const std::filesystem::path out = scratch ? std::filesystem::temp_directory_path() / folder
                                            : std::filesystem::path(options.out);
  if (scratch && Communicator::world().root()) std::filesystem::remove_all(out);
  Communicator::world().barrier();

  // What the figures need of the solver, taken after each step: the solver
  // lives inside run_simulation.
  PairTally tally;
  PhaseTimes phases, first_phases;
  double setup_seconds = 0.0, listed_entries = 0.0;
  std::size_t particles = 0, solver_bytes = 0, rebuilds = 0;
  double mean_neighbours = 0.0, simulated = 0.0;
  long steps = 0;
  const auto t0 = std::chrono::steady_clock::now();
  RunOptions run;
  run.out = out;
  run.threads = threads;
  run.quiet = true;
  run.after_step = [&](const Solver& solver) {
    tally.count(solver);
    const double c0 = omp_get_wtime();
    if (steps == 0) {
      // Up to the end of the first step, less the step itself.
      setup_seconds = seconds_since(t0) - tally.seconds - solver.phase_times().total();
      first_phases = solver.phase_times();
    }
    ++steps;
    phases = solver.phase_times();
    particles = solver.particles().owned();
    listed_entries += static_cast<double>(solver.neighbours().body.full_entries);
    mean_neighbours = solver.neighbours().body.mean_neighbours();
    rebuilds = solver.neighbour_rebuilds();
    simulated = solver.time();
    if (steps % 100 == 1) solver_bytes = std::max(solver_bytes, solver.bytes());
    tally.seconds += omp_get_wtime() - c0;
  };
  reset_peak_rss();
  const RunResult result = run_simulation(c, run);
  // Every rank's share, as for fixed steps.
  const Communicator world = Communicator::world();
  const double wall = world.max(seconds_since(t0) - tally.seconds);
  const double peak_mb = world.sum(peak_rss_mb());
  world.barrier();  // every rank's pieces written before rank 0 removes them
  tally.kernel_entries = world.sum(tally.kernel_entries);
  listed_entries = world.sum(listed_entries);
  mean_neighbours = world.sum(mean_neighbours * static_cast<double>(particles));
  particles = static_cast<std::size_t>(world.sum(static_cast<std::uint64_t>(particles)));
  mean_neighbours /= static_cast<double>(std::max<std::size_t>(particles, 1));
  solver_bytes = static_cast<std::size_t>(world.sum(static_cast<std::uint64_t>(solver_bytes)));
  if (scratch && world.root()) std::filesystem::remove_all(out);

  const double n = static_cast<double>(std::max<std::size_t>(particles, 1));
  const double s = static_cast<double>(std::max(steps, 1L));
  nlohmann::ordered_json j;
  j["case"] = bc.name;
  j["case_file"] = file.string();
  j["mode"] = "whole_run";
  if (!options.sets.empty()) j["overrides"] = options.sets;
  j["status"] = result.status == RunStatus::completed  ? "completed"
                : result.status == RunStatus::unstable ? "unstable"
                                                       : "interrupted";
  j["spacing_m"] = c.model.spacing;
  j["particles"] = particles;
  j["neighbours"] = mean_neighbours;
  j["steps"] = steps;
  j["wall_seconds"] = wall;
  j["particle_steps_per_second"] = n * s / wall;
  // Listed neighbours of every step (skin included), as the fixed-step
  // bench's figure counts them.
  j["pairs_per_second"] = listed_entries / wall;
  add_kernel_pairs(j, tally, n, s, wall);
  j["threads"] = threads;
  j["ranks"] = world.size();
  j["peak_rss_mb"] = peak_mb;  // (every rank's, added)
  j["bytes_per_particle"] = static_cast<double>(solver_bytes) / n;
  j["peak_bytes_per_particle"] = peak_mb * 1048576.0 / n;
  // The solver's phases per step; "output" is the rest of the steps' time:
  // the run's checks, frames, history, maps, snapshots and checkpoints.
  const double solver_seconds = phases.total() - first_phases.total();
  const double loop_seconds = std::max(0.0, wall - setup_seconds - first_phases.total());
  j["phases"] = {{"neighbours", phases.neighbours / s},
                 {"gradient", phases.gradient / s},
                 {"material", phases.material / s},
                 {"forces", phases.forces / s},
                 {"integration", phases.integration / s},
                 {"output", std::max(0.0, loop_seconds - solver_seconds) / s}};
  j["neighbour_rebuilds"] = rebuilds > 0 ? rebuilds - 1 : 0;
  j["setup_seconds"] = setup_seconds;
  j["mean_dt"] = simulated / s;
  j["projected_wall_seconds"] = wall;  // nothing projected: the whole run
  add_host(j);
  return j;
}

// On several MPI ranks (docs/parallel.md) rank 0 prints; every rank benches.
[[gnu::format(printf, 1, 2)]] void say_printf(const char* format, ...) {
  if (!Communicator::world().root()) return;
  std::va_list args;
  va_start(args, format);
  std::vprintf(format, args);
  va_end(args);
}

nlohmann::ordered_json run_case(const BenchCase& bc, const BenchOptions& options, int threads) {
  const std::filesystem::path file = cases_directory() / bc.file;
  std::vector<std::string> overrides = bc.overrides;
  overrides.insert(overrides.end(), options.sets.begin(), options.sets.end());
  const Case c = read_case(file, overrides);
  if (options.whole_run) return run_whole_case(bc, file, c, options, threads);
  const long steps_wanted = options.steps;
  const long steps = steps_wanted > 0 ? steps_wanted : bc.default_steps;

  reset_peak_rss();
  const auto setup0 = std::chrono::steady_clock::now();
  Model model = build_model(c);
  const Communicator world = Communicator::world();
  Solver solver(std::move(model.setup), std::move(model.store), world);
  model.store = ParticleStore{};  // the solver holds its own copy
  const double setup_seconds = seconds_since(setup0);

  const std::filesystem::path scratch =
      std::filesystem::temp_directory_path() /
      fmt::format("lamina-bench-{}-{}-{}", ::getpid(), world.rank(), bc.name);
  std::filesystem::create_directories(scratch);
  double output = 0.0, dt_sum = 0.0;
  BackgroundWriter frames;
  double next_output = c.run.output_interval;
  PairTally tally;
  const auto t0 = std::chrono::steady_clock::now();
  for (long k = 0; k < steps; ++k) {
    dt_sum += solver.step();
    tally.count(solver);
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
  // Every rank's share (the slowest rank's time: the steps wait for it).
  const double wall = world.max(seconds_since(t0) - tally.seconds);
  tally.kernel_entries = world.sum(tally.kernel_entries);
  std::filesystem::remove_all(scratch);

  const auto& p = solver.particles();
  const auto& lists = solver.neighbours();
  const double n = world.sum(static_cast<double>(p.owned()));
  const double neighbours =
      world.sum(static_cast<double>(p.owned()) * lists.body.mean_neighbours()) / n;
  const double solver_bytes = world.sum(static_cast<double>(solver.bytes()));
  const double peak_mb = world.sum(peak_rss_mb());
  const double per_step = wall / static_cast<double>(steps);
  const double mean_dt = dt_sum / static_cast<double>(steps);
  const PhaseTimes& ph = solver.phase_times();
  const double s = static_cast<double>(steps);

  nlohmann::ordered_json j;
  j["case"] = bc.name;
  j["case_file"] = file.string();
  j["mode"] = "steps";
  if (!options.sets.empty()) j["overrides"] = options.sets;
  j["spacing_m"] = c.model.spacing;
  j["particles"] = n;
  j["neighbours"] = neighbours;
  j["steps"] = steps;
  j["wall_seconds"] = wall;
  j["particle_steps_per_second"] = n * s / wall;
  // Listed neighbours (skin included) of the last list, kept as it was
  // defined; kernel_pairs_per_second counts those within the support.
  j["pairs_per_second"] = n * neighbours * s / wall;
  add_kernel_pairs(j, tally, n, s, wall);
  j["threads"] = threads;
  j["ranks"] = world.size();
  j["peak_rss_mb"] = peak_mb;  // (every rank's, added)
  // The solver's own data, and the process's peak while the case ran (the
  // memory per particle of docs/performance.md): libraries, rebuild and output transients
  // too.
  j["bytes_per_particle"] = solver_bytes / n;
  j["peak_bytes_per_particle"] = j["peak_rss_mb"].get<double>() * 1048576.0 / n;
  j["phases"] = {{"neighbours", ph.neighbours / s},   {"gradient", ph.gradient / s},
                 {"material", ph.material / s},       {"forces", ph.forces / s},
                 {"integration", ph.integration / s}, {"output", output / s}};
  j["neighbour_rebuilds"] = solver.neighbour_rebuilds() - 1;  // not counting the first
  j["setup_seconds"] = setup_seconds;
  j["mean_dt"] = mean_dt;
  j["projected_wall_seconds"] = setup_seconds + per_step * std::ceil(c.run.end_time / mean_dt);
  add_host(j);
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
  say_printf(
      "%-19s %9zu %6.1f %6.1f %6ld %9.2f %11.3g %9.3g %9.3g %6d %8.0f %7.0f %7.0f  %.2e %.2e %.2e "
      "%.2e %.2e %.2e | %.0f\n",
      label.c_str(), j["particles"].get<std::size_t>(), j["neighbours"].get<double>(),
      j["kernel_neighbours"].get<double>(), j["steps"].get<long>(), j["wall_seconds"].get<double>(),
      j["particle_steps_per_second"].get<double>(), j["pairs_per_second"].get<double>(),
      j["kernel_pairs_per_second"].get<double>(), threads, j["peak_rss_mb"].get<double>(),
      j["bytes_per_particle"].get<double>(), j["peak_bytes_per_particle"].get<double>(),
      ph["neighbours"].get<double>(), ph["gradient"].get<double>(), ph["material"].get<double>(),
      ph["forces"].get<double>(), ph["integration"].get<double>(), ph["output"].get<double>(),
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
  if (!options.out.empty() && !options.whole_run)
    throw InputError("lamina bench: --out is the folder of a whole run; give it with --steps all");
  std::vector<int> counts = options.threads;
  if (counts.empty()) counts = {omp_get_max_threads()};
  for (std::size_t a = 0; a < counts.size(); ++a)
    for (std::size_t b = a + 1; b < counts.size(); ++b)
      if (counts[a] == counts[b])
        throw InputError(
            fmt::format("lamina bench: --threads lists {} twice; give each count once", counts[a]));
  std::vector<std::string> names = options.cases;
  if (names.empty()) names = {"iso-plate", "paper-coarse"};
  if (!options.json) {
    const HostInfo& h = host_info();
    say_printf("# %s (AVX-512: %s); built for %s (%d bits)%s\n", h.cpu_model.c_str(),
               h.cpu_avx512 ? "yes" : "no", h.simd.c_str(), h.simd_bits,
               options.whole_run ? "; --steps all: whole runs, outputs on" : "");
    // neigh and pairs/s: listed neighbours (skin included); kneigh and
    // kpairs/s: those within the kernel support.
    say_printf("%-19s %9s %6s %6s %6s %9s %11s %9s %9s %6s %8s %7s %7s  %s\n", "case", "particles",
               "neigh", "kneigh", "steps", "wall_s", "p-steps/s", "pairs/s", "kpairs/s", "thr",
               "rss_MB", "B/part", "peakB/p",
               "s/step: neigh grad mat force integ out | projected s");
  }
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
          say_printf("%s\n", j.dump().c_str());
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
        say_printf("%s\n", median.dump().c_str());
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
        add_host(j);
        say_printf("%s\n", j.dump().c_str());
      } else {
        std::string each;
        for (double x : rounds) each += fmt::format(" {:.2f}", x);
        say_printf(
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
