// The `lamina` command: run, check, sweep, validate, ballistic, report, bench, --version. Exit
// codes are documented in docs/case-format.md: 0 success, 1 internal error, 2 bad input, 3
// unstable, 4 output could not be written, 130 interrupted.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <tuple>

#include <malloc.h>

#include "lamina/core/error.hpp"
#include "lamina/parallel/communicator.hpp"
#include "lamina/run/ballistic.hpp"
#include "lamina/run/bench.hpp"
#include "lamina/run/install_paths.hpp"
#include "lamina/run/report.hpp"
#include "lamina/run/simulation.hpp"
#include "lamina/run/study.hpp"
#include "lamina/setup/case_reader.hpp"

namespace {

std::atomic<bool> stop_requested{false};

extern "C" void on_signal(int) { stop_requested.store(true); }

int code(lamina::ExitCode c) { return static_cast<int>(c); }

// Keep freed memory for reuse instead of handing it back to the system and
// faulting it in again: a neighbour rebuild's buffers and a checkpoint's
// come and go every few steps, and a page fault costs about 9 us on the
// 2-core VM of docs/performance.md (frames were once copied out of the
// particles: a 24,640-particle copy took 14 ms, 0.4 ms with this). Blocks up to
// 32 MB (glibc's largest threshold) come from the heap, and up to 1 GB of
// free heap is kept; the peak resident memory does not change.
void keep_freed_memory() {
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
}

// Report how a run (fresh or resumed) ended and give its exit code.
int finish_run(const lamina::RunResult& r, const lamina::RunOptions& options) {
  using lamina::RunStatus;
  // (On several ranks every rank ends alike: rank 0 says how.)
  const bool say = lamina::Communicator::world().root();
  switch (r.status) {
    case RunStatus::completed:
      if (!options.quiet)
        std::fprintf(stderr, "done: results in %s (open %s)\n", options.out.c_str(),
                     (options.out / "report.html").c_str());
      return code(lamina::ExitCode::success);
    case RunStatus::unstable:
      if (say) std::fprintf(stderr, "error: the run went unstable: %s\n", r.message.c_str());
      return code(lamina::ExitCode::unstable);
    case RunStatus::interrupted:
      if (say)
        std::fprintf(stderr, "stopped: %s; results so far in %s\n", r.message.c_str(),
                     options.out.c_str());
      return 130;
  }
  return code(lamina::ExitCode::failure);
}

int lamina_main(int argc, char** argv);

// Report an error that ends the program. On several ranks: every rank says
// what it found (rank 0 plainly, the others with their rank, so that an
// error one rank alone meets is not lost), and input errors, which every
// rank meets alike, from rank 0 alone.
bool error_exit = false;  // lamina_main ended on an error (report_error)

void report_error(const char* prefix, const char* what, bool input) {
  error_exit = true;
  const lamina::Communicator world = lamina::Communicator::world();
  if (world.root())
    std::fprintf(stderr, "%s%s\n", prefix, what);
  else if (!input)
    std::fprintf(stderr, "[rank %d] %s%s\n", world.rank(), prefix, what);
}

}  // namespace

int main(int argc, char** argv) {
  lamina::ParallelSession mpi(argc, argv);
  const int rc = lamina_main(argc, argv);
  // An error on several ranks: the others may wait in a collective for the
  // rank that stopped; MPI_Abort ends them all (a run's own outcomes, such as
  // an unstable run, end every rank alike and return normally).
  if (error_exit && rc != 3 && lamina::Communicator::world().distributed())
    lamina::ParallelSession::abort(rc);
  return rc;
}

namespace {

int lamina_main(int argc, char** argv) {
  using namespace lamina;
  keep_freed_memory();
  CLI::App app{"lamina: SPH prediction of high-velocity impact damage in composite laminates"};
  app.set_version_flag("--version", version_string());
  app.require_subcommand(1);

  std::string case_path, out_dir;
  std::vector<std::string> sets;
  int threads = 0;
  bool quiet = false;

  std::string resume_dir;
  auto* run = app.add_subcommand("run", "run a case and write its results");
  auto* run_case = run->add_option("case", case_path, "the case file (TOML); or --resume DIR");
  auto* run_out = run->add_option("--out", out_dir, "output folder (default: out/<run.name>)");
  run->add_option("--resume", resume_dir,
                  "go on with the run in DIR from its newest checkpoint (DIR/checkpoints)")
      ->excludes(run_case)
      ->excludes(run_out);
  run->add_option("--set", sets, "override a case key: --set model.spacing=\"0.16 mm\"");
  run->add_option("--threads", threads, "OpenMP threads (default: all cores)")
      ->check(CLI::Range(1, 4096));
  run->add_flag("--quiet", quiet, "no progress lines");
  bool overwrite = false;
  run->add_flag("--overwrite", overwrite,
                "replace the results of an earlier run in the output folder");

  std::string velocities, resolution = "coarse", cases_dir = cases_directory().string();
  auto* sweep = app.add_subcommand("sweep", "run a case at several impact velocities");
  sweep->add_option("case", case_path, "the case file (TOML)")->required();
  sweep->add_option("--velocities", velocities, "impact speeds in m/s, e.g. 217,344,485,600,885")
      ->required();
  sweep->add_option("--out", out_dir, "output folder (default: out/<run.name>-sweep)");
  sweep->add_option("--set", sets, "override a case key for every member");
  sweep->add_option("--threads", threads, "OpenMP threads")->check(CLI::Range(1, 4096));
  sweep->add_flag("--quiet", quiet, "no progress lines");

  auto* validate = app.add_subcommand("validate", "run the paper's series and judge its findings");
  validate->add_option("--resolution", resolution, "coarse (0.16 mm) or paper (0.089 mm)")
      ->check(CLI::IsMember({"coarse", "paper"}));
  validate->add_option("--out", out_dir, "output folder (default: out/validate-<resolution>)");
  validate->add_option("--cases", cases_dir, "folder of the paper's cases");
  validate->add_option("--threads", threads, "OpenMP threads")->check(CLI::Range(1, 4096));
  validate->add_flag("--quiet", quiet, "no progress lines");

  std::string tolerance = "10", max_time;
  int curve_points = BallisticOptions{}.curve_points;
  auto* ballistic = app.add_subcommand(
      "ballistic", "find a case's ballistic limit and fit its residual-velocity curve");
  ballistic->add_option("case", case_path, "the case file (TOML)")->required();
  ballistic
      ->add_option("--velocities", velocities,
                   "the range LO:HI the limit is looked for in, m/s, e.g. 300:900")
      ->required();
  ballistic->add_option("--tolerance", tolerance,
                        "the bracket's width at which bisection stops (default 10 m/s)");
  ballistic
      ->add_option("--curve-points", curve_points,
                   "members above the limit for the Lambert-Jonas fit (default 4)")
      ->check(CLI::Range(1, 100));
  ballistic->add_option("--max-time", max_time,
                        "the latest a member may run to (default: automatic, docs/outputs.md)");
  ballistic->add_option("--out", out_dir, "output folder (default: out/<run.name>-ballistic)");
  ballistic->add_option("--set", sets, "override a case key for every member");
  ballistic->add_option("--threads", threads, "OpenMP threads")->check(CLI::Range(1, 4096));
  ballistic->add_flag("--quiet", quiet, "no progress lines");

  auto* check = app.add_subcommand("check", "validate a case and print the resolved model");
  check->add_option("case", case_path, "the case file (TOML)")->required();
  check->add_option("--set", sets, "override a case key");
  check->add_option("--threads", threads, "OpenMP threads")->check(CLI::Range(1, 4096));

  BenchOptions bench_options;
  auto* bench =
      app.add_subcommand("bench", "time fixed cases and print speed, phase split and memory");
  bench->add_option("--case", bench_options.cases, "paper, paper-coarse or iso-plate (repeatable)")
      ->check(CLI::IsMember(bench_case_names()));
  std::string bench_steps;
  bench
      ->add_option("--steps", bench_steps,
                   "steps from first contact (default: per case), or all: the whole run as lamina "
                   "run does it, outputs included")
      ->check(CLI::Validator(
          [](const std::string& v) -> std::string {
            if (v == "all") return {};
            return CLI::Range(1L, 100000000L)(v);
          },
          "all or 1..100000000"));
  bench->add_option(
      "--out", bench_options.out,
      "with --steps all: the run's output folder (default: a temporary one, removed)");
  bench
      ->add_option(
          "--threads", bench_options.threads,
          "OpenMP threads; several (--threads 1,2) run in turn and give the speedup over the first")
      ->delimiter(',')
      ->check(CLI::Range(1, 4096));
  bench->add_flag("--json", bench_options.json, "one JSON object per line");
  bench
      ->add_option("--repeat", bench_options.repeat,
                   "runs of each case; the last line is the median run (by wall time)")
      ->check(CLI::Range(1, 1000));
  bench->add_option("--set", bench_options.sets,
                    "override a key of the bench case, e.g. --set model.spacing=\"0.12 mm\"");

  std::vector<std::string> report_dirs;
  std::string report_out;
  auto* report = app.add_subcommand(
      "report", "write report.html again for a run or a study, or compare several runs");
  report
      ->add_option("folders", report_dirs,
                   "run folders (summary.json) or one study (sweep.csv, ballistic.json)")
      ->required();
  report->add_option("--out", report_out,
                     "the page to write (several runs: default comparison.html here)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return code(ExitCode::bad_input);
  }

  const Communicator world = Communicator::world();
  if (!world.root()) quiet = true;
  if (world.distributed() && !*run && !*sweep && !*validate && !*bench) {
    report_error("error: ",
                 "on several MPI ranks lamina run, sweep, validate and bench run; the others run "
                 "on one process for now (docs/parallel.md)",
                 true);
    return code(ExitCode::bad_input);
  }
  try {
    if (*bench) {
      if (bench_steps == "all")
        bench_options.whole_run = true;
      else if (!bench_steps.empty())
        bench_options.steps = std::stol(bench_steps);
      run_bench(bench_options);
      return code(ExitCode::success);
    }
    if (*report) {
      std::vector<std::filesystem::path> folders(report_dirs.begin(), report_dirs.end());
      const auto page = write_report(folders, report_out);
      std::printf("%s\n", page.c_str());
      return code(ExitCode::success);
    }
    if (*sweep || *validate || *ballistic) {
      std::signal(SIGINT, on_signal);
      std::signal(SIGTERM, on_signal);
      RunOptions run_options;
      run_options.threads = threads;
      run_options.quiet = quiet;
      run_options.stop_requested = &stop_requested;
      bool ok = false;
      if (*ballistic) {
        BallisticOptions options;
        std::tie(options.low, options.high) = parse_velocity_range(velocities);
        options.tolerance = parse_speed_option(tolerance, "--tolerance");
        options.curve_points = curve_points;
        if (!max_time.empty()) options.max_time = parse_time_option(max_time, "--max-time");
        options.sets = sets;
        options.run = run_options;
        options.out = out_dir.empty() ? std::filesystem::path("out") /
                                            (read_case(case_path, sets).run.name + "-ballistic")
                                      : std::filesystem::path(out_dir);
        ok = run_ballistic(case_path, options);
        std::fprintf(stderr, "ballistic: results in %s\n",
                     (options.out / "ballistic.json").c_str());
      } else if (*sweep) {
        SweepOptions options;
        options.velocities = parse_velocities(velocities);
        options.sets = sets;
        options.run = run_options;
        options.out = out_dir.empty() ? std::filesystem::path("out") /
                                            (read_case(case_path, sets).run.name + "-sweep")
                                      : std::filesystem::path(out_dir);
        ok = run_sweep(case_path, options);
        if (world.root())
          std::fprintf(stderr, "sweep: table in %s\n", (options.out / "sweep.csv").c_str());
      } else {
        ValidateOptions options;
        options.resolution = resolution;
        options.cases = cases_dir;
        options.run = run_options;
        options.out = out_dir.empty() ? std::filesystem::path("out") / ("validate-" + resolution)
                                      : std::filesystem::path(out_dir);
        ok = run_validate(options);
      }
      if (stop_requested.load()) return 130;
      return ok ? code(ExitCode::success) : code(ExitCode::failure);
    }
    if (*run && case_path.empty() && resume_dir.empty()) {
      std::fprintf(stderr, "error: run needs a case file or --resume DIR\n");
      return code(ExitCode::bad_input);
    }
    if (*run && !resume_dir.empty()) {
      std::signal(SIGINT, on_signal);
      std::signal(SIGTERM, on_signal);
      RunOptions options;
      options.out = resume_dir;
      options.threads = threads;
      options.quiet = quiet;
      options.stop_requested = &stop_requested;
      return finish_run(resume_simulation(sets, options), options);
    }
    const Case c = read_case(case_path, sets);
    if (*check) {
      std::fputs(describe_model(c, threads).c_str(), stdout);
      std::printf("%s: ok\n", case_path.c_str());
      return code(ExitCode::success);
    }
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    RunOptions options;
    options.out = out_dir.empty() ? std::filesystem::path("out") / c.run.name
                                  : std::filesystem::path(out_dir);
    options.threads = threads;
    options.quiet = quiet;
    options.stop_requested = &stop_requested;
    // One run's results are not silently replaced by another's (as Abaqus
    // asks before it replaces a job's files); the studies' members and
    // --resume decide for themselves.
    // (On several ranks every rank looks before rank 0 writes: the barrier below.)
    if (!overwrite)
      for (const char* file :
           {"summary.json", "history.csv", "particles.pvd", "case.resolved.toml", "checkpoints"})
        if (std::filesystem::exists(options.out / file))
          throw InputError(
              fmt::format("--out {}: the folder already holds the results of a run ({}); pass "
                          "--overwrite to replace them, or go on with that run with "
                          "lamina run --resume {}",
                          options.out.string(), file, options.out.string()));
    world.barrier();
    if (!quiet)
      std::fprintf(
          stderr, "%s: running case \"%s\" into %s%s\n", version_string().c_str(),
          c.run.name.c_str(), options.out.c_str(),
          world.distributed() ? fmt::format(" on {} MPI ranks", world.size()).c_str() : "");
    return finish_run(run_simulation(c, options), options);
  } catch (const InputError& e) {
    report_error("error: ", e.what(), true);
    return code(ExitCode::bad_input);
  } catch (const IoError& e) {
    report_error("error: ", e.what(), false);
    return code(ExitCode::io_failure);
  } catch (const InstabilityError& e) {
    report_error("error: the run went unstable: ", e.what(), false);
    return code(ExitCode::unstable);
  } catch (const std::exception& e) {
    report_error("internal error: ", (std::string(e.what()) + " (please report this)").c_str(),
                 false);
    return code(ExitCode::failure);
  }
  return code(ExitCode::failure);
}

}  // namespace
