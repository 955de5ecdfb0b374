// The CSV records of a run, written as it runs and read back for review:
//   trace.csv     one row per propagation step (TraceWriter, read_trace);
//   learning.csv  one row per learning iteration (LearningWriter, read_learning).
// The columns are docs/experiment.md's ("Trace"). robian run's files and the workbench's
// recording are written by these, so they have the same columns and the same number formats.
//
// One thread writes (the observer that drains the samples). Allocation-free per row.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include "telemetry/telemetry.h"

namespace robian {

// A CSV file written row by row, which says what went wrong rather than throwing mid-run.
class CsvWriter {
 public:
  // Throws std::runtime_error naming the file when it cannot be created. `what` names the file's
  // kind in messages ("the trace").
  CsvWriter(const std::filesystem::path& path, const char* header, const char* what);
  void flush();
  // "" while every row went through; else the file and the system's reason ("No space left on
  // device"), known from the first row that could not be written. Nothing more is written then.
  const std::string& error() const { return error_; }
  // Closes the file, and throws std::runtime_error with error() when any row could not be
  // written; the file then ends at its last whole row, never in the middle of one.
  void finish();

 protected:
  bool open() const { return out_.is_open(); }
  void write_line(const char* line, int size);

 private:
  void note_failure();

  std::filesystem::path path_;
  const char* what_;
  std::ofstream out_;
  std::string error_;
};

class TraceWriter : public CsvWriter {
 public:
  static constexpr const char* kHeader =
      "time,stage,fx,fy,fz,mx,my,mz,out_x,out_y,out_z,target_x,target_y,target_z,pos_x,pos_y,pos_z,"
      "ext_x,ext_y,ext_z,cost,version,in_x,in_y,in_z,err_x,err_y,err_z,bearing,fallen,cop_x,cop_z,margin";
  // The headers before the stance, and before the network's inputs and errors, were written:
  // such traces are still read.
  static constexpr const char* kHeaderWithoutStance =
      "time,stage,fx,fy,fz,mx,my,mz,out_x,out_y,out_z,target_x,target_y,target_z,pos_x,pos_y,pos_z,"
      "ext_x,ext_y,ext_z,cost,version,in_x,in_y,in_z,err_x,err_y,err_z";
  static constexpr const char* kHeaderWithoutInputs =
      "time,stage,fx,fy,fz,mx,my,mz,out_x,out_y,out_z,target_x,target_y,target_z,pos_x,pos_y,pos_z,"
      "ext_x,ext_y,ext_z,cost,version";

  // An empty path writes nothing.
  explicit TraceWriter(const std::filesystem::path& path) : CsvWriter(path, kHeader, "the trace") {}

  // One row; `offset` is added to the sample's time (a stage that starts its clock at 0), and
  // `stage` is the stage's number (runtime/stages.h: 0 stand, 1 learn, 2 steer).
  void write(const StepSample& s, double offset, int stage);
};

class LearningWriter : public CsvWriter {
 public:
  static constexpr const char* kHeader =
      "time,iteration,outcome,learning,clipped,holding,loss,grad_norm,eta,step_norm,version,w_hidden,"
      "w_output,bias,tau_min,tau_mean,tau_max,guard_ratio,guard_reverts,guard_new_best,guard_holds,"
      "trips,replay_accepted,replay_rejected,replay_ratio";

  // An empty path writes nothing.
  explicit LearningWriter(const std::filesystem::path& path)
      : CsvWriter(path, kHeader, "the learning record") {}
  void write(const LearnSample& s, double offset);
};

// A trace read back (robian run's trace.csv, a workbench recording, a partial trace, a
// reference's trace): every row as the step sample that wrote it (its time the row's), its
// stage, and the reason a partial trace gives on its last line ("# interrupted: ..."), if any.
// Throws FileError naming the file, the line and the column of the first problem: another
// header, a row of another width, a value that is not a finite number, a time that goes back.
struct TraceRow {
  int stage = 0;
  StepSample sample;
};
struct Trace {
  std::vector<TraceRow> rows;
  std::string ends;    // a partial trace's last line, without its "# "
  bool inputs = true;  // the rows have the inputs and errors (false: an older trace, zeros there)
};
Trace read_trace(const std::filesystem::path& path);
Trace parse_trace(std::string_view text, const std::filesystem::path& source);

// learning.csv read back, with the same checks (guard_ratio may be nan: no window judged yet).
std::vector<LearnSample> read_learning(const std::filesystem::path& path);
std::vector<LearnSample> parse_learning(std::string_view text, const std::filesystem::path& source);

// "applied", "short_history", "missing_parameters", "rejected": learning.csv's outcome column.
std::string_view learn_outcome_name(std::uint32_t outcome);

}  // namespace robian
