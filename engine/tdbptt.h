// Truncated dynamic back-propagation through time, TDBPTT (paper §3.2, eq. 9-16,
// appendices A and B): weights, biases and time constants learn on-line from a window of
// the W_T newest stored propagation steps.
//
// With e_j(t) the error injected on output j for the output y_j(t), the window's cost is
//   E = sum_t dt * sum_j e_j(t) y_j(t)      (eq. 9; e_j stands for dCost/dy_j, eq. 2)
// with the state before the window held constant. One learning iteration is the paper's
// four stages:
//   A photograph()          copy the window out of the history
//   B backpropagate_costs() Z_j(t) = dE/dy_j(t) from its three sources (eq. 15-16, B1-B4)
//   C compute_gradient()    dE/dw, dE/db, dE/dT (eq. 12-14, A2-A4)
//   D update()              theta -= eta * grad (eq. 10), guarded
// When the window spans an update, stage B and C use, for every step, the parameter set that
// produced it (the learner keeps the recent sets it made); assuming one constant set along
// the window makes the gradient blow up (Scesa et al., ICANN 2006).
//
// With a loop model (engine/loop_model.h) the learner is in the closed-loop mode: E is the
// model's quadratic cost on the measured inputs, and stage B adds to each output's Z the path
// through the plant to the later inputs and on through the network again; the injected errors
// are then unused. The photograph then holds W_T credited steps and the model's lags after them,
// so that each credited output is charged every later cost it causes; the lags' own outputs
// are not credited (their consequences fall beyond the photograph).
//
// The learner owns the parameters' evolution: it starts from a set, and each applied update
// makes the next version. Every stage allocates nothing and never throws; the constructor and
// set_settings() throw std::invalid_argument on bad settings.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string_view>
#include <vector>

#include "engine/ctrnn.h"
#include "engine/history.h"
#include "engine/loop_model.h"

namespace robian {

// How stage D turns the gradient into a step.
enum class StepRule {
  kGradient,  // eq. 10: theta -= eta * grad
  // Ours: each parameter's step normalised by running moments of its gradient (Adam: Kingma
  // and Ba, 2015), theta -= eta * m / (sqrt(v) + eps); a step is then at most about eta per
  // parameter whatever the gradient's scale, which differs by orders of magnitude between
  // weights, biases and time constants, and between a push and a quiet stretch.
  kNormalized,
};
std::string_view to_string(StepRule rule);
StepRule parse_step_rule(std::string_view name);  // "gradient" or "normalized"; throws otherwise

// Adam's running moments of a gradient (StepRule::kNormalized) and the step they give: one
// piece for the on-line learner's stage D and for replay (engine/replay.h). Allocation-free
// once sized.
struct NormalizedStep {
  Eigen::VectorXd moment1, moment2;
  std::uint64_t updates = 0;
  void resize(Eigen::Index size) {
    moment1.setZero(size);
    moment2.setZero(size);
    updates = 0;
  }
  // Takes g into the moments and writes theta - eta m1_hat / (sqrt(m2_hat) + eps) into out.
  template <typename Derived>
  void apply(const Eigen::VectorXd& theta, const Eigen::MatrixBase<Derived>& g, double eta, double beta1,
             double beta2, Eigen::VectorXd& out) {
    moment1 = beta1 * moment1 + (1.0 - beta1) * g;
    moment2 = beta2 * moment2 + (1.0 - beta2) * g.cwiseAbs2();
    ++updates;
    const double k1 = 1.0 - std::pow(beta1, static_cast<double>(updates));
    const double k2 = 1.0 - std::pow(beta2, static_cast<double>(updates));
    constexpr double kEps = 1e-12;
    out = theta.array() - eta * (moment1.array() / k1) / ((moment2.array() / k2).sqrt() + kEps);
  }
};

struct LearnerSettings {
  double eta = 0.001;  // learning step eta (eq. 10; Table III)
  StepRule step_rule = StepRule::kGradient;
  double beta1 = 0.9, beta2 = 0.999;  // kNormalized: the moments' forgetting factors, in [0, 1[
  // The step decays as eta / (1 + k / eta_decay_updates) over the k applied updates; 0: constant.
  double eta_decay_updates = 0.0;
  int window = 10;         // W_T, stored states back-propagated through (Table III)
  double clip_norm = 0.0;  // clip the gradient's 2-norm to this; 0 disables
  bool learn_weights = true;
  bool learn_bias = true;
  bool learn_tau = true;
  double tau_max = std::numeric_limits<double>::infinity();  // optional ceiling on T_j
  double tau_min = 0.0;  // optional floor on T_j (dt is always one, eq. 7)

  // Throws std::invalid_argument naming the bad field. max_window is the learner's capacity.
  void validate(const NetworkSpec& spec, int max_window) const;
};

enum class LearnOutcome {
  kApplied,            // parameters updated, version incremented
  kShortHistory,       // fewer than W_T stored steps (W_T + the loop's lags, closed loop): nothing done
  kMissingParameters,  // a stored step's parameter version is no longer kept: nothing done
  kRejectedNonFinite,  // non-finite gradient or result: parameters untouched, step counted
};

struct LearnReport {
  LearnOutcome outcome = LearnOutcome::kShortHistory;
  double loss = 0.0;       // E over the window (eq. 9)
  double grad_norm = 0.0;  // 2-norm of the applied (masked) gradient before clipping
  bool clipped = false;
  std::uint64_t version = 0;  // parameter version after the iteration
};

class TdbpttLearner {
 public:
  // max_window bounds W_T for the learner's life (the workspace is sized once).
  // kept_versions is how many recent parameter sets are kept for windows that span updates;
  // 0 means max_window + 1, enough for an update after every propagation step.
  TdbpttLearner(const NetworkSpec& spec, const Parameters& initial, const LearnerSettings& settings,
                int max_window, int kept_versions = 0);

  const NetworkSpec& spec() const { return spec_; }
  const LearnerSettings& settings() const { return settings_; }
  // eta, W_T and the rest may change between iterations; throws and changes nothing if invalid.
  void set_settings(const LearnerSettings& settings);

  // The newest parameter set: what propagation should use, tagged with version().
  const Parameters& parameters() const { return kept_[slot(version_)]; }
  std::uint64_t version() const { return version_; }
  // Switches to the closed-loop mode with this model (validated; throws and changes nothing if
  // it does not fit). Allocates: call it before learning starts, not from a real-time task.
  void set_loop_model(const LoopModel& model);
  bool closed_loop() const { return closed_loop_; }
  const LoopModel& loop_model() const { return loop_; }

  // Replaces the parameters (network reset or load) as a new version; validates first.
  void reset_parameters(const Parameters& p);

  // Stage A. False if the history holds fewer than W_T steps (W_T + lags in the closed-loop mode).
  [[nodiscard]] bool photograph(const History& history);
  // Stage B. kMissingParameters if a photographed step's version is no longer kept.
  [[nodiscard]] LearnOutcome backpropagate_costs();
  // Stage C: gradient() and loss() for the photograph.
  void compute_gradient();
  // Stage D.
  LearnOutcome update(LearnReport* report = nullptr);
  // A, B, C and D in order.
  LearnReport iterate(const History& history);

  const Parameters& gradient() const { return gradient_; }
  double loss() const { return loss_; }
  // Back-propagated costs of the photograph: driven x W_T (W_T + the loop model's lags in the
  // closed-loop mode), column 0 the oldest step.
  Eigen::Ref<const Eigen::MatrixXd> costs() const { return z_.topLeftCorner(d_, window_); }

  std::uint64_t applied_steps() const { return applied_; }
  // The step the next update takes: eta decayed over the updates applied so far (eq. 10's eta).
  double current_eta() const {
    return settings_.eta_decay_updates > 0.0
               ? settings_.eta / (1.0 + static_cast<double>(applied_) / settings_.eta_decay_updates)
               : settings_.eta;
  }
  std::uint64_t rejected_steps() const { return rejected_; }
  std::uint64_t missing_parameter_steps() const { return missing_; }

 private:
  int slot(std::uint64_t version) const { return static_cast<int>(version % kept_.size()); }
  const Parameters* find(std::uint64_t version) const;
  // Sizes stages A to C's workspace for photographs of up to `columns` steps.
  void size_photograph(int columns);
  // Prepares what stage B needs of the set in slot `s` (the padded driven-to-driven weights).
  void prepare_slot(int s);

  NetworkSpec spec_;
  LearnerSettings settings_;
  int max_window_;
  int d_;     // driven neurons (hidden + outputs)
  int rows_;  // d_ padded to whole SIMD blocks (History::padded); padding rows stay zero

  // Recent parameter sets, version v in slot v % size; version_ is the newest. For small
  // networks each also gets its driven-to-driven weights as a zero-padded rows_ x rows_
  // matrix, so that B's product runs in whole blocks.
  std::vector<Parameters> kept_;
  std::vector<std::uint64_t> kept_version_;
  std::vector<Eigen::MatrixXd> kept_driven_w_;
  std::uint64_t version_ = 0;

  // The photograph (stage A), column 0 the oldest step.
  int window_ = 0;          // columns in use
  Eigen::MatrixXd y_prev_;  // n x max_window
  Eigen::MatrixXd f_;       // rows_ x max_window
  Eigen::MatrixXd e_;       // outputs x max_window
  std::vector<std::uint64_t> step_version_;
  std::vector<int> step_slot_;

  // Stages B and C; every matrix rows_ x max_window.
  Eigen::MatrixXd s_;                  // S_j = dt / T_j of each step's parameters
  Eigen::MatrixXd z_;                  // Z_j(t)
  Eigen::MatrixXd delta_;              // Z_j(t) S_j f'(x_j): shared by eq. 12, 13 and B1
  Eigen::VectorXd carry_;              // Z^1 + Z^3 flowing to the step before (rows_)
  Eigen::VectorXd grad_b_, grad_tau_;  // padded accumulators (rows_)
  // The closed-loop mode's model of the loop.
  LoopModel loop_;
  bool closed_loop_ = false;
  // dE/du_i(t) of every photographed input, then dE/dc_k(t) of every cost signal ((inputs +
  // outputs) x columns); the responses stacked the same way.
  Eigen::MatrixXd lambda_;
  Eigen::MatrixXd stacked_response_;

  Parameters gradient_;
  Parameters candidate_;       // stage D's result before it is published
  NormalizedStep normalized_;  // kNormalized: the gradient's running moments
  double loss_ = 0.0;

  std::uint64_t applied_ = 0, rejected_ = 0, missing_ = 0;
};

}  // namespace robian
