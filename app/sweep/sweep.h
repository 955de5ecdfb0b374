// A sweep's directory and how its points run (docs/sweeps.md):
//
//   DIR/sweep.json              the grid, every point's settings and command, the code version
//   DIR/runs/<id>/experiment.json, point.json    what the point runs, written before anything runs
//   DIR/runs/<id>/status.json   running, ok, failed or interrupted, with the exit status and message
//   DIR/runs/<id>/report.json, network.json [, trace.csv], stdout.txt, stderr.txt   its results
//
// Every backend runs the same thing per point, `robian sweep point DIR ID` (run_point below), so a
// point's record does not depend on where it ran: GNU parallel on this machine or over ssh, or a
// Slurm array task.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "app/sweep/grid.h"

namespace robian::sweep {

enum class PointState { kPending, kRunning, kOk, kFailed, kInterrupted };
const char* to_string(PointState s);

struct PointStatus {
  PointState state = PointState::kPending;
  int exit_status = 0;  // of robian run; 128 + N when a signal N ended it
  std::string message;  // why it failed: robian run's last line on stderr
  double wall_s = 0.0;  // robian run's, from start to exit
  std::string host;
};

// Reads DIR/runs/<id>/status.json; a point is kOk only when its report.json is there and whole.
// A status left "running" by a process that is gone reads as kRunning: only the backends know.
// With check_report false, "ok" is taken from status.json alone (cheap: for progress counts).
PointStatus read_point_status(const std::filesystem::path& dir, const std::string& id,
                              bool check_report = true);

// Writes DIR/sweep.json and each point's experiment.json and point.json (each through a temporary
// file and a rename). `robian` is the executable the points run; `backend` is recorded.
void write_sweep(const Grid& grid, const std::filesystem::path& dir, const std::filesystem::path& robian,
                 const std::string& backend);

// The points whose result is not complete (not kOk), in grid order.
std::vector<std::string> pending_points(const Grid& grid, const std::filesystem::path& dir);

// Runs a point's command with its output in the point's directory and records its status; the
// exit status is robian run's. SIGINT and SIGTERM are passed on to robian run, which stops cleanly.
// Several in turn (a batch); after a stop signal the rest stay pending. Returns 130 when stopped,
// else the last non-zero exit status, else 0.
int run_points(const std::filesystem::path& dir, const std::vector<std::string>& ids);
// The same for line `task` (from 0) of a tasks file (DIR/slurm/tasks-N.txt): a Slurm array index.
int run_task(const std::filesystem::path& dir, const std::filesystem::path& tasks, long task);

struct LocalOptions {
  int jobs = 0;                  // 0: GNU parallel's default (one per core)
  int batch = 0;                 // points per GNU parallel job; 0: by the points per job slot
  std::filesystem::path joblog;  // default DIR/joblog.txt
  std::filesystem::path sshloginfile;
  bool progress = true;  // the progress bar, on a terminal only
};

struct SlurmOptions {
  int throttle = 0;  // at most this many tasks at once (%N); 0: no limit
  int cpus_per_task = 1;
  std::string partition, time, mem;
  std::vector<std::string> sbatch_args;  // more #SBATCH lines, e.g. --account=lab
  bool dry_run = false;                  // write DIR/sweep.sbatch only
  bool wait = false;                     // sbatch --wait: return when the array is done
};

// Refuses a DIR or robian path the backend would misread (a '{' for GNU parallel, a blank or % in
// an #SBATCH line), naming it; run_local and run_slurm assume it passed.
void check_backend_paths(const std::string& backend, const std::filesystem::path& dir,
                         const std::filesystem::path& robian);

// Runs the pending points through GNU parallel; returns 0 when every point of the grid is kOk,
// 1 when any is not (failed, or left unfinished), 130 when stopped by SIGINT or SIGTERM (the running points
// stop cleanly and the next run resumes). Prints a one-line summary on stderr.
int run_local(const Grid& grid, const std::filesystem::path& dir, const std::filesystem::path& robian,
              const LocalOptions& options);

// Writes DIR/sweep.sbatch (one array task per pending point) and DIR/slurm/tasks-N.txt, and
// submits it with sbatch unless dry_run; returns sbatch's exit status (0 when written only),
// or with wait, 130 when stopped while waiting. Throws when sbatch gives no job id.
int run_slurm(const Grid& grid, const std::filesystem::path& dir, const std::filesystem::path& robian,
              const SlurmOptions& options);

}  // namespace robian::sweep
