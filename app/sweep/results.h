// A sweep's results (docs/sweeps.md): from DIR/sweep.json and each point's status and report,
//
//   DIR/results.csv   one row per point: its settings, then its figures, then wall_s and status
//   DIR/summary.md    per setting (every axis but the seed), the mean, min and max over seeds
//   DIR/figures/      heat maps over eta x W_T per error mode, learning curves (sweep_figures.py)
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace robian::sweep {

struct Collected {
  std::size_t points = 0, ok = 0, failed = 0, unfinished = 0;
  bool figures = false;         // the figures were drawn
  std::string figures_problem;  // why not
};

// Writes results.csv and summary.md, then the figures with `python3 script DIR` (python is
// $ROBIAN_PYTHON, else /usr/bin/python3 when it exists, else python3). Throws FileError when
// DIR/sweep.json is missing or not a sweep record.
Collected collect(const std::filesystem::path& dir, const std::filesystem::path& figures_script);

// One CSV field: quoted when it holds a comma, a quote or a line break (RFC 4180).
std::string csv_field(const std::string& text);

}  // namespace robian::sweep
