// robian sweep --grid GRID.json --out DIR [--backend local|slurm] [...]
// robian sweep collect DIR
// robian sweep point DIR (ID | --task N)
//
// Runs an experiment over a grid of settings, each point a `robian run` in DIR/runs/<id>/, through
// GNU parallel or a Slurm job array, then gathers DIR/results.csv, summary.md and figures/
// (docs/sweeps.md).
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>

#include "app/robian/commands.h"
#include "app/support/install_paths.h"
#include "app/sweep/grid.h"
#include "app/sweep/results.h"
#include "app/sweep/sweep.h"
#include "base/format.h"

namespace robian::cli {
namespace {

namespace fs = std::filesystem;

struct SweepOptions {
  std::string grid, out, backend = "local", collect_dir, point_dir;
  std::vector<std::string> point_ids;
  std::optional<long> task;
  std::string tasks;
  sweep::LocalOptions local;
  sweep::SlurmOptions slurm;
  std::string joblog, sshloginfile;
  bool quiet = false, dry_run = false;
};

// One sweep at a time per directory: two would run the same points twice.
class DirectoryLock {
 public:
  explicit DirectoryLock(const fs::path& dir) {
    const fs::path lock = dir / "sweep.lock";
    // Not close-on-exec: GNU parallel and its jobs inherit the lock, so that it holds while any of
    // them runs, even if this process is killed.
    fd_ = ::open(lock.c_str(), O_CREAT | O_RDWR, 0644);
    if (fd_ < 0) throw std::runtime_error(cat(lock.string(), ": cannot open (", std::strerror(errno), ")"));
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      ::close(fd_);
      throw std::runtime_error(
          cat(dir.string(), ": another robian sweep is running there (", lock.string(), ")"));
    }
  }
  ~DirectoryLock() { ::close(fd_); }
  DirectoryLock(const DirectoryLock&) = delete;
  DirectoryLock& operator=(const DirectoryLock&) = delete;

 private:
  int fd_ = -1;
};

int report_collected(const fs::path& dir) {
  const auto c = sweep::collect(dir, app::resource("scripts/sweep_figures.py"));
  std::cout << "results: " << c.ok << " of " << c.points << " points ok, " << c.failed << " failed";
  if (c.unfinished > 0) std::cout << ", " << c.unfinished << " not finished";
  std::cout << "; wrote " << (dir / "results.csv").string() << ", summary.md"
            << (c.figures ? " and figures/" : "") << "\n";
  if (!c.figures) std::cerr << "robian sweep: warning: " << c.figures_problem << "\n";
  return c.failed + c.unfinished > 0 ? 1 : 0;
}

int run_sweep(SweepOptions& o) {
  if (o.backend != "local" && o.backend != "slurm")
    throw std::invalid_argument(cat("--backend ", o.backend, ": expected local or slurm"));
  const bool slurm = o.backend == "slurm";
  if (slurm && (o.local.jobs > 0 || o.local.batch > 0 || !o.joblog.empty() || !o.sshloginfile.empty()))
    throw std::invalid_argument("--jobs, --batch, --joblog and --sshloginfile go with --backend local");
  if (!slurm &&
      (o.slurm.throttle > 0 || o.slurm.cpus_per_task != 1 || !o.slurm.partition.empty() ||
       !o.slurm.time.empty() || !o.slurm.mem.empty() || !o.slurm.sbatch_args.empty() || o.slurm.wait))
    throw std::invalid_argument(
        "--throttle, --cpus-per-task, --partition, --time, --mem, --sbatch-arg and --wait go with --backend "
        "slurm");
  if (!o.sshloginfile.empty() && !fs::is_regular_file(o.sshloginfile))
    throw std::invalid_argument(cat("--sshloginfile ", o.sshloginfile, ": not a file"));
  for (const auto& arg : o.slurm.sbatch_args)
    if (arg.rfind("--", 0) != 0 || arg.find('\n') != std::string::npos)
      throw std::invalid_argument(
          cat("--sbatch-arg ", arg, ": expected one sbatch option, such as --account=lab"));
  for (const auto* value : {&o.slurm.partition, &o.slurm.time, &o.slurm.mem})
    if (value->find_first_of(" \t\n'\"") != std::string::npos)
      throw std::invalid_argument(
          cat("--partition, --time, --mem \"", *value, "\": a Slurm value has no blanks or quotes"));

  // Everything is read and checked before anything is written or runs.
  const sweep::Grid grid = sweep::load_grid(o.grid);
  const fs::path dir = fs::absolute(o.out).lexically_normal();
  const fs::path robian = app::executable_path();
  sweep::check_backend_paths(o.backend, dir, robian);
  fs::create_directories(dir);
  const DirectoryLock lock(dir);
  sweep::write_sweep(grid, dir, robian, o.backend);
  std::cerr << "robian sweep: " << grid.points.size() << " points over " << grid.axes.size()
            << (grid.axes.size() == 1 ? " axis in " : " axes in ") << dir.string() << "\n";
  if (slurm) {
    o.slurm.dry_run = o.dry_run;
    const int status = sweep::run_slurm(grid, dir, robian, o.slurm);
    if (o.slurm.wait && !o.dry_run && status != 130) {
      const int collected = report_collected(dir);
      return status != 0 ? status : collected;
    }
    return status;
  }
  if (o.dry_run) {
    const auto pending = sweep::pending_points(grid, dir);
    std::cout << pending.size() << " of " << grid.points.size() << " points to run; each runs:\n";
    for (const auto& id : pending)
      std::cout << "  " << robian.string() << " sweep point " << dir.string() << " " << id << "\n";
    return 0;
  }
  o.local.joblog = o.joblog;
  o.local.sshloginfile = o.sshloginfile;
  o.local.progress = !o.quiet;
  const int status = sweep::run_local(grid, dir, robian, o.local);
  if (status == 130) return status;
  const int collected = report_collected(dir);
  return status != 0 ? status : collected;
}

}  // namespace

Runner add_sweep_command(CLI::App& app) {
  auto o = std::make_shared<SweepOptions>();
  CLI::App* sweep = app.add_subcommand(
      "sweep", "Run an experiment over a grid of settings (GNU parallel or Slurm) and gather the results");
  sweep->add_option("--grid", o->grid, "grid file (resources/sweeps/example.json; docs/sweeps.md)");
  sweep->add_option("--out", o->out,
                    "directory of the sweep: sweep.json, runs/, results.csv, summary.md, figures/");
  sweep->add_option("--backend", o->backend, "local (GNU parallel) or slurm (a job array)")
      ->capture_default_str();
  sweep
      ->add_option("--jobs", o->local.jobs,
                   "local: points at once (GNU parallel --jobs; default one per core)")
      ->check(CLI::Range(1, 4096));
  sweep
      ->add_option(
          "--batch", o->local.batch,
          "local: points per GNU parallel job (default: the points per job slot over 2, from 1 to 64)")
      ->check(CLI::Range(1, 10000));
  sweep->add_option("--joblog", o->joblog, "local: GNU parallel's job log (default DIR/joblog.txt)");
  sweep->add_option(
      "--sshloginfile", o->sshloginfile,
      "local: run on these ssh hosts (GNU parallel --sshloginfile; DIR on a shared file system)");
  sweep->add_option("--throttle", o->slurm.throttle, "slurm: at most this many array tasks at once (%N)")
      ->check(CLI::Range(1, 100000));
  sweep->add_option("--cpus-per-task", o->slurm.cpus_per_task, "slurm: CPUs per array task")
      ->check(CLI::Range(1, 1024));
  sweep->add_option("--partition", o->slurm.partition, "slurm: the partition");
  sweep->add_option("--time", o->slurm.time, "slurm: time limit per task (such as 00:10:00)");
  sweep->add_option("--mem", o->slurm.mem, "slurm: memory per task (such as 1G)");
  sweep->add_option("--sbatch-arg", o->slurm.sbatch_args, "slurm: one more #SBATCH option (repeatable)");
  sweep->add_flag("--wait", o->slurm.wait, "slurm: wait for the array to finish, then collect");
  sweep->add_flag("--dry-run", o->dry_run,
                  "write the sweep's files (and, for slurm, DIR/sweep.sbatch) but run or submit nothing");
  sweep->add_flag("--quiet", o->quiet, "no progress bar");

  CLI::App* collect = sweep->add_subcommand("collect", "Gather DIR's results.csv, summary.md and figures/");
  collect->add_option("DIR", o->collect_dir, "the sweep's directory")->required();
  CLI::App* point = sweep->add_subcommand("point", "Run one point of DIR (what GNU parallel and Slurm run)");
  point->add_option("DIR", o->point_dir, "the sweep's directory")->required();
  point->add_option("ID", o->point_ids, "the points' ids (their directories under DIR/runs), run in turn");
  point
      ->add_option("--task", o->task,
                   "the point on this line of the tasks file, from 0 (a Slurm array index)")
      ->check(CLI::Range(0L, 100000L));
  point->add_option("--tasks", o->tasks, "with --task: the tasks file (default DIR/slurm/tasks-1.txt)");

  return [sweep, collect, point, o]() -> int {
    if (!sweep->parsed()) return -1;
    if (collect->parsed()) return report_collected(fs::absolute(o->collect_dir).lexically_normal());
    if (point->parsed()) {
      if (o->point_ids.empty() == !o->task) {
        std::cerr << "robian sweep point: give either ID or --task N\n";
        return 2;
      }
      const fs::path dir = fs::absolute(o->point_dir).lexically_normal();
      if (!o->tasks.empty() && !o->task) {
        std::cerr << "robian sweep point: --tasks goes with --task N\n";
        return 2;
      }
      const fs::path tasks = o->tasks.empty() ? dir / "slurm" / "tasks-1.txt" : fs::path(o->tasks);
      return o->task ? sweep::run_task(dir, tasks, *o->task) : sweep::run_points(dir, o->point_ids);
    }
    if (o->grid.empty() || o->out.empty()) {
      std::cerr << "robian sweep: --grid GRID.json and --out DIR are required (or: sweep collect DIR)\n";
      return 2;
    }
    return run_sweep(*o);
  };
}

}  // namespace robian::cli
