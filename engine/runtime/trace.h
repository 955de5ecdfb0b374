// The CSV trace of a run: one row per propagation step, the columns of docs/experiment.md
// ("Trace"). robian run's trace.csv and the workbench's recording are both written by it, so
// they have the same columns and the same number formats.
//
// One thread writes (the observer that drains the step samples). Allocation-free per row.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include "engine/telemetry/telemetry.h"

namespace robian {

class TraceWriter {
 public:
  static constexpr const char* kHeader =
      "time,stage,fx,fy,fz,mx,my,mz,out_x,out_y,out_z,target_x,target_y,target_z,pos_x,pos_y,pos_z,"
      "ext_x,ext_y,ext_z,cost,version";

  // An empty path writes nothing. Throws std::runtime_error naming the file when it cannot be
  // created.
  explicit TraceWriter(const std::filesystem::path& path);

  // One row; `offset` is added to the sample's time (a stage that starts its clock at 0), and
  // `stage` is the stage's number (engine/runtime/stages.h: 0 stand, 1 learn, 2 steer). After a
  // write error (a full disk) it writes nothing more, and error() says what went wrong.
  void write(const StepSample& s, double offset, int stage);
  void flush();
  // "" while every row went through; else the file and the system's reason ("No space left on
  // device"), known from the first row that could not be written.
  const std::string& error() const { return error_; }
  // Closes the file, and throws std::runtime_error with error() when any row could not be
  // written; the file then ends at its last whole row, never in the middle of one.
  void finish();

 private:
  void note_failure();

  std::filesystem::path path_;
  std::ofstream out_;
  std::string error_;
};

// A trace read back (robian run's trace.csv, a workbench recording, a partial trace): every row
// as the step sample that wrote it (its time the row's), its stage, and the reason a partial
// trace gives on its last line ("# interrupted: ..."), if any. Throws FileError naming the file,
// the line and the column of the first problem: another header, a row of another width, a
// value that is not a finite number, a time that goes back.
struct TraceRow {
  int stage = 0;
  StepSample sample;
};
struct Trace {
  std::vector<TraceRow> rows;
  std::string ends;  // a partial trace's last line, without its "# "
};
Trace read_trace(const std::filesystem::path& path);
Trace parse_trace(std::string_view text, const std::filesystem::path& source);

}  // namespace robian
