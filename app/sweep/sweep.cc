#include "app/sweep/sweep.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <optional>
#include <sstream>
#include <thread>

#include "app/support/install_paths.h"
#include "app/sweep/process.h"
#include "base/format.h"
#include "base/json_config.h"
#include "base/text_file.h"

namespace robian::sweep {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::string quote_sh(const std::string& word) {
  std::string out = "'";
  for (char c : word) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

fs::path point_dir(const fs::path& dir, const std::string& id) { return dir / "runs" / id; }

std::string hostname() {
  char name[256] = {};
  return gethostname(name, sizeof name - 1) == 0 ? std::string(name) : std::string("unknown");
}

std::string iso_time() {
  const std::time_t now = std::time(nullptr);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  return text;
}

Json read_json(const fs::path& path) { return parse_json(read_text_file(path)); }

std::vector<std::string> command_of(const Grid& grid, const fs::path& dir, const fs::path& robian,
                                    const Point& point) {
  const fs::path at = point_dir(dir, point.id);
  std::vector<std::string> cmd{robian.string(), "run",       "--config", (at / "experiment.json").string(),
                               "--out",         at.string(), "--quiet"};
  if (!grid.run.trace) cmd.push_back("--no-trace");
  if (!grid.run.references) cmd.push_back("--no-references");
  if (grid.run.reference_curves) cmd.push_back("--reference-curves");
  if (grid.run.single_thread && grid.run.references) cmd.push_back("--single-thread");
  return cmd;
}

// Writes text unless the file already holds it (a rerun leaves a finished point's files as they were).
void write_if_changed(const fs::path& path, const std::string& text) {
  std::error_code ec;
  if (fs::is_regular_file(path, ec)) {
    try {
      if (read_text_file(path) == text) return;
    } catch (const std::exception&) {
    }
  }
  write_text_file(path, text);
}

struct Counts {
  std::size_t ok = 0, failed = 0, running = 0, pending = 0;
};
// From the status files alone when `check_reports` is false (the progress bar, every 500 ms).
Counts count(const Grid& grid, const fs::path& dir, bool check_reports = true) {
  Counts c;
  for (const auto& point : grid.points) switch (read_point_status(dir, point.id, check_reports).state) {
      case PointState::kOk:
        ++c.ok;
        break;
      case PointState::kFailed:
        ++c.failed;
        break;
      case PointState::kRunning:
        ++c.running;
        break;
      default:
        ++c.pending;
    }
  return c;
}

std::string duration_text(double s) {
  if (s < 60) return cat(static_cast<int>(s + 0.5), " s");
  if (s < 3600) return cat(static_cast<int>(s / 60), " min ", static_cast<int>(s) % 60, " s");
  return cat(static_cast<int>(s / 3600), " h ", static_cast<int>(s / 60) % 60, " min");
}

// The Slurm jobs this sweep submitted, oldest first (DIR/slurm/jobs.txt).
std::vector<std::string> slurm_jobs(const fs::path& dir) {
  std::vector<std::string> jobs;
  const fs::path file = dir / "slurm" / "jobs.txt";
  std::error_code ec;
  if (!fs::exists(file, ec)) return jobs;
  std::istringstream in(read_text_file(file));
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) jobs.push_back(line);
  return jobs;
}

// The newest of them if squeue still lists it (queued or running); nothing without squeue.
std::optional<std::string> queued_job(const fs::path& dir) {
  const auto jobs = slurm_jobs(dir);
  if (jobs.empty()) return std::nullopt;
  const fs::path answer = dir / "slurm" / "squeue.out";
  try {
    const int status =
        wait_passing_signals(spawn({"squeue", "-h", "-o", "%i", "-j", jobs.back()}, answer, answer));
    if (status == 0 && !last_line(answer).empty()) return jobs.back();
  } catch (const std::exception&) {
    // no squeue on this machine: no Slurm job can be running from here
  }
  return std::nullopt;
}

}  // namespace

const char* to_string(PointState s) {
  switch (s) {
    case PointState::kPending:
      return "pending";
    case PointState::kRunning:
      return "running";
    case PointState::kOk:
      return "ok";
    case PointState::kFailed:
      return "failed";
    case PointState::kInterrupted:
      return "interrupted";
  }
  return "?";
}

PointStatus read_point_status(const fs::path& dir, const std::string& id, bool check_report) {
  PointStatus s;
  const fs::path at = point_dir(dir, id);
  std::error_code ec;
  if (!fs::exists(at / "status.json", ec)) return s;
  try {
    const Json j = read_json(at / "status.json");
    const std::string state = j.at("state").get<std::string>();
    s.exit_status = j.value("exit_status", 0);
    s.message = j.value("message", std::string());
    s.wall_s = j.value("wall_s", 0.0);
    s.host = j.value("host", std::string());
    if (state == "running") s.state = PointState::kRunning;
    if (state == "failed") s.state = PointState::kFailed;
    if (state == "interrupted") s.state = PointState::kInterrupted;
    if (state == "ok" && !check_report) s.state = PointState::kOk;
    if (state == "ok" && check_report) {
      // Whole and ours: the report is written last by robian run, through a rename.
      const Json report = read_json(at / "report.json");
      s.state = report.value("format", "") == "robian-report" ? PointState::kOk : PointState::kPending;
    }
  } catch (const std::exception&) {
    s = PointStatus{};  // unreadable or cut: run it again
  }
  return s;
}

void write_sweep(const Grid& grid, const fs::path& dir, const fs::path& robian, const std::string& backend) {
  fs::create_directories(dir / "runs");
  Json record{{"format", "robian-sweep-record"},
              {"version", 1},
              {"created_by", app::version_line("robian")},
              {"grid_file", fs::absolute(grid.source).lexically_normal().string()},
              {"grid", grid.document},
              {"experiment", grid.experiment.string()},
              {"backend", backend},
              {"run",
               {{"trace", grid.run.trace},
                {"references", grid.run.references},
                {"reference_curves", grid.run.reference_curves},
                {"single_thread", grid.run.single_thread}}}};
  Json axes = Json::array();
  for (const auto& axis : grid.axes) axes.push_back({{"name", axis.name}, {"values", axis.labels}});
  record["axes"] = axes;
  Json points = Json::array();
  for (const auto& point : grid.points) {
    const auto labels = point_labels(grid, point);
    Json settings = Json::object();
    for (std::size_t a = 0; a < grid.axes.size(); ++a) settings[grid.axes[a].name] = labels[a];
    const auto command = command_of(grid, dir, robian, point);
    const fs::path at = point_dir(dir, point.id);
    fs::create_directories(at);
    write_if_changed(at / "experiment.json", point.experiment.dump(2) + "\n");
    const Json entry{{"id", point.id}, {"settings", settings}, {"command", command}};
    write_if_changed(at / "point.json",
                     Json{{"format", "robian-sweep-point"}, {"version", 1}, {"point", entry}}.dump(2) + "\n");
    points.push_back(entry);
  }
  record["points"] = points;
  write_text_file(dir / "sweep.json", record.dump(2) + "\n");
}

std::vector<std::string> pending_points(const Grid& grid, const fs::path& dir) {
  std::vector<std::string> ids;
  for (const auto& point : grid.points)
    if (read_point_status(dir, point.id).state != PointState::kOk) ids.push_back(point.id);
  return ids;
}

namespace {

// The point's command, from its point.json; throws FileError naming the file.
std::vector<std::string> point_command(const fs::path& file) {
  try {
    const Json point = read_json(file);
    if (!point.is_object() || point.value("format", "") != "robian-sweep-point")
      throw FileError(file, "not a robian-sweep-point file");
    const auto command = point.at("point").at("command").get<std::vector<std::string>>();
    if (command.empty()) throw FileError(file, "point.command: empty");
    return command;
  } catch (const FileError&) {
    throw;
  } catch (const std::exception& e) {
    throw FileError(file, cat("not a valid point file (", e.what(), ")"));
  }
}

int run_one(const fs::path& dir, const std::string& id) {
  const fs::path at = point_dir(dir, id);
  std::vector<std::string> command;
  std::string problem;
  try {
    command = point_command(at / "point.json");
  } catch (const std::exception& e) {
    problem = e.what();  // recorded as the point's failure; the batch goes on
  }
  if (!problem.empty() && !fs::is_directory(at)) throw std::invalid_argument(problem);
  Json status{{"format", "robian-sweep-status"},
              {"version", 1},
              {"id", id},
              {"state", "running"},
              {"host", hostname()},
              {"pid", static_cast<long>(getpid())},
              {"started", iso_time()}};
  write_text_file(at / "status.json", status.dump(2) + "\n");
  const auto start = Clock::now();
  int exit_status = problem.empty() ? 127 : 1;
  std::string message = problem;
  if (problem.empty()) try {
      const pid_t pid = spawn(command, at / "stdout.txt", at / "stderr.txt");
      exit_status = wait_passing_signals(pid);
      if (exit_status != 0) message = last_line(at / "stderr.txt");
      if (exit_status > 128 && message.empty()) message = cat("killed by signal ", exit_status - 128);
    } catch (const std::exception& e) {
      message = e.what();
    }
  const double wall = std::chrono::duration<double>(Clock::now() - start).count();
  const bool interrupted = stop_signal() != 0 || exit_status == 130;
  status["state"] = exit_status == 0 ? "ok" : interrupted ? "interrupted" : "failed";
  status["exit_status"] = exit_status;
  status["message"] = message;
  status["wall_s"] = wall;
  status["finished"] = iso_time();
  status.erase("pid");
  write_text_file(at / "status.json", status.dump(2) + "\n");
  return exit_status;
}

}  // namespace

int run_points(const fs::path& dir, const std::vector<std::string>& ids) {
  for (const auto& id : ids)
    if (id.size() != 12 || id[0] != 'p' || id.find_first_not_of("0123456789abcdef", 1) != std::string::npos)
      throw std::invalid_argument(cat("point ", id, ": not a point id (p and 11 hexadecimal digits)"));
  catch_stop_signals();
  int worst = 0;
  for (const auto& id : ids) {
    if (stop_signal() != 0) return 130;  // the rest stay pending: the next run resumes them
    if (const int status = run_one(dir, id); status != 0) worst = status;
  }
  return stop_signal() != 0 ? 130 : worst;
}

int run_task(const fs::path& dir, const fs::path& tasks, long task) {
  std::istringstream in(read_text_file(tasks));
  std::string id;
  for (long i = 0; i <= task && std::getline(in, id);) ++i;
  if (!id.empty() && id.back() == '\r') id.pop_back();
  if (task < 0 || !in) throw FileError(tasks, cat("task ", task, ": there is no such line"));
  return run_points(dir, {id});
}

void check_backend_paths(const std::string& backend, const fs::path& dir, const fs::path& robian) {
  if (backend == "local") {
    for (const auto& path : {dir, robian})
      if (path.string().find('{') != std::string::npos)
        throw std::invalid_argument(cat(path.string(),
                                        ": a path with '{' in it, which GNU parallel would take for a "
                                        "replacement string; use another directory"));
  } else {
    // Slurm reads DIR in #SBATCH lines, which it splits at blanks and where it expands %.
    for (const auto& path : {dir, robian})
      if (path.string().find_first_not_of(
              "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789/._-+=@,:~") !=
          std::string::npos)
        throw std::invalid_argument(cat(path.string(),
                                        ": Slurm's #SBATCH lines cannot hold this path (a blank, %, a "
                                        "quote or another special character); use a plain one"));
  }
}

int run_local(const Grid& grid, const fs::path& dir, const fs::path& robian, const LocalOptions& options) {
  if (const auto queued = queued_job(dir))
    throw std::runtime_error(cat("Slurm job ", *queued, " of this sweep is still in the queue (squeue -j ",
                                 *queued, "): its points would run twice"));
  const auto pending = pending_points(grid, dir);
  const std::size_t total = grid.points.size();
  if (pending.empty()) {
    std::cerr << "robian sweep: all " << total << " points are complete; nothing to run\n";
    return 0;
  }
  // Points in batches when there are many per job slot: GNU parallel notices that a job has ended
  // only after a sleep that grows with the job's length (about a tenth of it, at most 1 s), so a
  // point per job costs 0.1 to 0.3 s each for points of a few seconds (docs/sweeps.md). Each line
  // of pending.txt is one job; its points are interleaved over the grid (job j takes points j,
  // j + jobs, ...) so that slow and fast settings mix and the slots finish together.
  const std::size_t slots = options.jobs > 0 ? static_cast<std::size_t>(options.jobs)
                                             : std::max(1u, std::thread::hardware_concurrency());
  // Over ssh hosts the slots are unknown here: a point per job.
  const std::size_t batch = options.batch > 0 ? static_cast<std::size_t>(options.batch)
                            : !options.sshloginfile.empty()
                                ? 1
                                : std::clamp<std::size_t>(pending.size() / (2 * slots), 1, 64);
  const std::size_t jobs = (pending.size() + batch - 1) / batch;
  std::string list;
  for (std::size_t j = 0; j < jobs; ++j) {
    for (std::size_t i = j; i < pending.size(); i += jobs) list += (i == j ? "" : " ") + pending[i];
    list += "\n";
  }
  write_text_file(dir / "pending.txt", list);
  // A stopped point gets 10 s to stop cleanly (robian run may finish a reference run first).
  std::vector<std::string> argv{"parallel",
                                "--will-cite",
                                "--quote",
                                "--halt",
                                "never",
                                "--termseq",
                                "TERM,10000,KILL,25",
                                "--colsep",
                                " ",
                                "--joblog",
                                (options.joblog.empty() ? dir / "joblog.txt" : options.joblog).string()};
  if (options.jobs > 0) argv.insert(argv.end(), {"--jobs", std::to_string(options.jobs)});
  if (!options.sshloginfile.empty())
    argv.insert(argv.end(), {"--sshloginfile", options.sshloginfile.string()});
  argv.insert(argv.end(), {"--arg-file", (dir / "pending.txt").string(), robian.string(), "sweep", "point",
                           dir.string()});
  std::cerr << "robian sweep: " << pending.size() << " of " << total << " points to run"
            << (pending.size() < total ? " (the others are complete)" : "") << "\n";

  catch_stop_signals();
  const bool bar = options.progress && isatty(STDERR_FILENO);
  const auto start = Clock::now();
  auto last_draw = start - std::chrono::seconds(10);
  const std::size_t done_before = total - pending.size();
  auto draw = [&] {
    if (!bar || Clock::now() - last_draw < std::chrono::milliseconds(500)) return;
    last_draw = Clock::now();
    const Counts c = count(grid, dir, false);
    const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    const std::size_t finished_now = c.ok + c.failed - std::min(c.ok + c.failed, done_before);
    const std::size_t left = total - c.ok - c.failed;
    const std::string eta =
        finished_now == 0
            ? "ETA -"
            : "ETA " + duration_text(elapsed / static_cast<double>(finished_now) * static_cast<double>(left));
    const int width = 24,
              filled = static_cast<int>(width * (c.ok + c.failed) / std::max<std::size_t>(total, 1));
    std::fprintf(stderr, "\r[%s%s] %zu/%zu done, %zu failed, %zu running, %s   ",
                 std::string(filled, '#').c_str(), std::string(width - filled, '.').c_str(), c.ok + c.failed,
                 total, c.failed, c.running, eta.c_str());
    std::fflush(stderr);
  };
  const pid_t pid = spawn(argv, {}, {});
  const int parallel_status = wait_passing_signals(pid, draw);
  if (bar) std::fprintf(stderr, "\r%100s\r", "");
  const bool stopped = stop_signal() != 0;
  restore_stop_signals();

  const Counts c = count(grid, dir);
  const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  std::cerr << "robian sweep: " << c.ok << " of " << total << " points ok, " << c.failed << " failed";
  if (c.pending + c.running > 0) std::cerr << ", " << c.pending + c.running << " not finished";
  std::cerr << " (" << duration_text(elapsed) << ")\n";
  if (stopped) {
    std::cerr << "robian sweep: stopped; run the same command again to resume\n";
    return 130;
  }
  if (parallel_status == 127 || parallel_status == 255)
    throw std::runtime_error(cat("GNU parallel failed (exit status ", parallel_status,
                                 "); is it installed (Debian package parallel)?"));
  if (c.failed > 0) {
    for (const auto& point : grid.points)
      if (const auto s = read_point_status(dir, point.id); s.state == PointState::kFailed)
        std::cerr << "robian sweep: point " << point.id << " failed (exit status " << s.exit_status
                  << "): " << s.message << "\n";
  }
  return c.ok == total ? 0 : 1;
}

int run_slurm(const Grid& grid, const fs::path& dir, const fs::path& robian, const SlurmOptions& options) {
  const auto pending = pending_points(grid, dir);
  if (pending.empty()) {
    std::cerr << "robian sweep: all " << grid.points.size() << " points are complete; nothing to submit\n";
    return 0;
  }
  fs::create_directories(dir / "slurm");
  // A queued array reads its own tasks file: a second submission must not change the points of the
  // first. So each has its own, and none is made while the last one is still in the queue.
  const std::vector<std::string> jobs = slurm_jobs(dir);
  if (!options.dry_run)
    if (const auto queued = queued_job(dir))
      throw std::runtime_error(cat("Slurm job ", *queued, " of this sweep is still in the queue (squeue -j ",
                                   *queued, "); wait for it, or scancel it, before submitting again"));
  const fs::path tasks = dir / "slurm" / cat("tasks-", jobs.size() + 1, ".txt");
  std::string list;
  for (const auto& id : pending) list += id + "\n";
  write_text_file(tasks, list);
  std::ostringstream script;
  script << "#!/bin/sh\n"
         << "# robian sweep: one Slurm array task per point still to run (" << pending.size() << " of "
         << grid.points.size() << "); written by " << app::version_line("robian") << ".\n"
         << "# Submit with: sbatch " << (dir / "sweep.sbatch").string() << "\n"
         << "# Then, once the array is done: robian sweep collect " << dir.string() << "\n"
         << "#SBATCH --job-name=robian-sweep\n"
         << "#SBATCH --array=0-" << pending.size() - 1;
  if (options.throttle > 0) script << "%" << options.throttle;
  script << "\n#SBATCH --ntasks=1\n#SBATCH --cpus-per-task=" << options.cpus_per_task << "\n"
         << "#SBATCH --output=" << (dir / "slurm" / "%A_%a.log").string() << "\n";
  if (!options.partition.empty()) script << "#SBATCH --partition=" << options.partition << "\n";
  if (!options.time.empty()) script << "#SBATCH --time=" << options.time << "\n";
  if (!options.mem.empty()) script << "#SBATCH --mem=" << options.mem << "\n";
  for (const auto& arg : options.sbatch_args) script << "#SBATCH " << arg << "\n";
  script << "exec " << quote_sh(robian.string()) << " sweep point " << quote_sh(dir.string()) << " --tasks "
         << quote_sh(tasks.string()) << " --task \"$SLURM_ARRAY_TASK_ID\"\n";
  const fs::path sbatch = dir / "sweep.sbatch";
  write_text_file(sbatch, script.str());
  fs::permissions(sbatch, fs::perms::owner_exec | fs::perms::group_exec, fs::perm_options::add);
  if (options.dry_run) {
    std::cout << "wrote " << sbatch.string() << " (" << pending.size()
              << " array tasks); submit it with: sbatch " << sbatch.string() << "\n";
    return 0;
  }
  std::vector<std::string> argv{"sbatch", "--parsable"};
  if (options.wait) argv.push_back("--wait");
  argv.push_back(sbatch.string());
  const fs::path answer = dir / "slurm" / "sbatch.out";
  catch_stop_signals();
  const int status = wait_passing_signals(spawn(argv, answer, {}));
  restore_stop_signals();
  if (stop_signal() != 0) {
    std::cerr << "robian sweep: stopped while waiting for the array; it goes on in Slurm's queue\n";
    return 130;
  }
  std::string job = last_line(answer);
  if (job.empty() && status != 0) throw std::runtime_error(cat("sbatch failed (exit status ", status, ")"));
  if (const auto semicolon = job.find(';'); semicolon != std::string::npos)
    job.resize(semicolon);  // ;cluster
  std::string record;
  for (const auto& j : jobs) record += j + "\n";
  write_text_file(dir / "slurm" / "jobs.txt", record + job + "\n");
  std::cout << "submitted " << pending.size() << " array tasks as Slurm job " << job << "\n";
  if (!options.wait) std::cout << "once it is done: robian sweep collect " << dir.string() << "\n";
  return status;
}

}  // namespace robian::sweep
