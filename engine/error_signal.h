// Error signals e_j that couple a controlled system to the learner (appendix B2: "this
// calculation depends on the criterion to minimize"), stand-alone, for tests and tools; and the
// Axis and Wrench types. The product's error injection (eq. 4 with the period-mean forces, the
// sensitivity and closed-loop modes) is BalanceController::record_state's
// (engine/runtime/balance_controller.cc), which does not call these.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string_view>
#include <vector>

namespace robian {

enum class Axis { kX = 0, kY = 1, kZ = 2 };
std::string_view to_string(Axis axis);
// "x", "y", "z" (either case); throws std::invalid_argument otherwise.
Axis parse_axis(std::string_view name);

// The 6-axis wrench measured at O0 in the sensor frame: forces in N, moments in N m.
struct Wrench {
  std::array<double, 3> force{};   // F_X, F_Y, F_Z
  std::array<double, 3> moment{};  // M_X, M_Y, M_Z
};

// (a) The paper's signal (eq. 1-4): the error on output j is the force component of the
// axis that output drives, e_j = gain_j * (F_axis - offset_axis). The Y offset is the
// torso's weight, so that F_Y "minus the weight" is what is driven to zero (§6.2). The sign
// of gain_j encodes which way the mass must move to lower the force.
struct ForceErrorSignal {
  struct Channel {
    Axis axis = Axis::kX;
    double gain = 1.0;
  };
  std::vector<Channel> channels{{Axis::kX, 1.0}, {Axis::kY, 1.0}, {Axis::kZ, 1.0}};  // per output
  std::array<double, 3> offset{0.0, 0.0, 0.0};  // N, subtracted from F_X, F_Y, F_Z

  // Throws std::invalid_argument naming the channel or offset at fault.
  void validate(int outputs) const;
  // e (size outputs). Allocation-free.
  void compute(const Wrench& wrench, Eigen::Ref<Eigen::VectorXd> e) const;
};

// (b) Supervised tracking, for identification and tests: e = y - target, the derivative of
// the instantaneous cost 0.5 |y - target|^2.
struct TrackingErrorSignal {
  static void compute(const Eigen::Ref<const Eigen::VectorXd>& outputs,
                      const Eigen::Ref<const Eigen::VectorXd>& target, Eigen::Ref<Eigen::VectorXd> e) {
    e = outputs - target;
  }
};

}  // namespace robian
