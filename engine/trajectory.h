// Recorded input/error trajectories and the gradient one learning iteration computes over
// them: the engine side of `robian grad`.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string_view>

#include "engine/ctrnn.h"

namespace robian {

// One row per propagation step: the inputs clamped at that step and the errors injected for
// the outputs it produced.
struct Trajectory {
  Eigen::MatrixXd inputs;  // steps x inputs
  Eigen::MatrixXd errors;  // steps x outputs
  int steps() const { return static_cast<int>(inputs.rows()); }
};

// CSV with a header naming in_0..in_{k-1} and e_0..e_{m-1} (any order, no other columns) and
// at least one row. Throws FileError naming the file, line and column at fault.
Trajectory load_trajectory_csv(const std::filesystem::path& path, int inputs, int outputs);
Trajectory parse_trajectory_csv(std::string_view text, const std::filesystem::path& source, int inputs,
                                int outputs);

struct WindowGradient {
  double loss = 0.0;    // E over the window (eq. 9)
  Parameters gradient;  // dE/d(w, b, T); zero where a parameter does not exist
};

// Starting from initial_state (all n neurons), propagates every row, keeps the last `window`
// steps and runs stages A-C of one TDBPTT iteration: the state before the window is held
// constant. Throws std::invalid_argument if window is not in [1, steps] or shapes disagree.
WindowGradient window_gradient(const NetworkSpec& spec, const Parameters& parameters,
                               const Eigen::Ref<const Eigen::VectorXd>& initial_state,
                               const Trajectory& trajectory, int window);

}  // namespace robian
