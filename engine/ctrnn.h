// Continuous-time recurrent neural network (paper §3, eq. 5-8).
//
// Neurons are ordered inputs | hidden | outputs. Input neurons are clamped to the current
// inputs; every other ("driven") neuron j integrates
//   x_j(t)      = sum_i w_ij y_i(t) + b_j                      (eq. 6)
//   y_j(t + dt) = S_j f(x_j(t)) + (1 - S_j) y_j(t),  S_j = dt / T_j in ]0, 1]   (eq. 7-8)
// which is the explicit Euler step of T_j dy_j/dt = -y_j + f(x_j)   (eq. 5).
//
// The model (NetworkSpec + Parameters) is read-only during a step; PropagationState is the
// caller-owned workspace. propagate() allocates nothing and never throws.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <string_view>

namespace robian {

enum class Activation { kTanh, kLogistic };

std::string_view to_string(Activation activation);
// Accepts "tanh" and "logistic" (alias "sigmoid"); throws std::invalid_argument otherwise.
Activation parse_activation(std::string_view name);

// How many neurons of each role; the default is the 6-5-3 network of §6.1.
struct Topology {
  int inputs = 6;
  int hidden = 5;
  int outputs = 3;

  int size() const { return inputs + hidden + outputs; }
  // Neurons that integrate eq. 6-8: hidden and outputs, stored after the inputs.
  int driven() const { return hidden + outputs; }
  int first_output() const { return inputs + hidden; }
  friend bool operator==(const Topology&, const Topology&) = default;
};

// What stays fixed for a run: shape, activation, integration step.
struct NetworkSpec {
  Topology topology;
  Activation activation = Activation::kTanh;
  double dt = 0.01;  // propagation period in seconds (10 ms in §5)

  int size() const { return topology.size(); }
  // Throws std::invalid_argument naming the bad field.
  void validate() const;
  friend bool operator==(const NetworkSpec&, const NetworkSpec&) = default;
};

// Weights, biases and time constants in one flat vector (so one buffer serves the learner,
// gradient clipping, publication and files), with views:
//   weights(): n x n, column-major, weights()(i, j) = w_ij, the connection from i to j;
//   bias(), tau(): n entries each. Input neurons' columns, bias and tau are unused.
// The same type holds gradients, with the same layout.
class Parameters {
 public:
  Parameters() = default;
  explicit Parameters(int n);  // all zero

  int neurons() const { return n_; }

  Eigen::Map<Eigen::MatrixXd> weights() { return {flat_.data(), n_, n_}; }
  Eigen::Map<const Eigen::MatrixXd> weights() const { return {flat_.data(), n_, n_}; }
  Eigen::VectorBlock<Eigen::VectorXd> bias() { return flat_.segment(n_ * n_, n_); }
  Eigen::VectorBlock<const Eigen::VectorXd> bias() const { return flat_.segment(n_ * n_, n_); }
  Eigen::VectorBlock<Eigen::VectorXd> tau() { return flat_.segment(n_ * n_ + n_, n_); }
  Eigen::VectorBlock<const Eigen::VectorXd> tau() const { return flat_.segment(n_ * n_ + n_, n_); }

  Eigen::VectorXd& flat() { return flat_; }
  const Eigen::VectorXd& flat() const { return flat_; }

  friend bool operator==(const Parameters& a, const Parameters& b) {
    return a.n_ == b.n_ && a.flat_ == b.flat_;
  }

 private:
  int n_ = 0;
  Eigen::VectorXd flat_;
};

// Checks that p fits spec: right size, everything finite, driven neurons' T_j >= dt.
// Throws std::invalid_argument naming the first offending entry.
void validate_parameters(const NetworkSpec& spec, const Parameters& p);

// How the initial parameters are drawn, every entry independently.
enum class InitRule {
  // Table III: weights uniform in [weight_min, weight_max], T_j uniform in ]tau_min, tau_max].
  kTable3,
  // Ours, the generic start (docs/engine.md): weights uniform in +-gain / sqrt(n), n the neurons
  // every driven neuron sums over (eq. 6), so that x_j has the same spread whatever the
  // topology; T_j log-uniform in [tau_min, tau_max], as many slow neurons as fast ones.
  kScaled,
};
std::string_view to_string(InitRule rule);
InitRule parse_init_rule(std::string_view name);  // "table3" or "scaled"; throws otherwise

// Initial parameter ranges; defaults per Table III. The table is silent on biases: we draw
// them from [-1, 1].
struct InitRanges {
  InitRule rule = InitRule::kTable3;
  double weight_min = -5.0, weight_max = 5.0;  // kTable3
  double gain = 1.0;                           // kScaled
  double bias_min = -1.0, bias_max = 1.0;
  double tau_min = 0.0;  // T_j >= max(tau_min, dt); Table III's draw is from ]dt, tau_max]
  double tau_max = 1.0;
  void validate(double dt) const;
};

// The initialisation from a seed, by ranges.rule. The draw uses our own mapping of
// std::mt19937_64's raw output, so the same seed gives the same network on every standard
// library. Weights into input neurons are 0, input neurons' bias 0 and tau dt.
Parameters initial_parameters(const NetworkSpec& spec, const InitRanges& ranges, std::uint64_t seed);

// Caller-owned workspace of one propagation step.
struct PropagationState {
  Eigen::VectorXd y;       // y(t) of all n neurons; inputs hold the last clamped inputs
  Eigen::VectorXd y_prev;  // y before the last step, inputs clamped: what eq. 6 summed
  Eigen::VectorXd f;       // f(x_j) of the driven neurons at the last step (size driven())

  explicit PropagationState(const NetworkSpec& spec);
  void reset() {
    y.setZero();
    y_prev.setZero();
    f.setZero();
  }
};

// One step of eq. 6-8: clamps y's input neurons to inputs (size topology.inputs), then
// advances every driven neuron. Allocation-free; never throws. Non-finite values propagate
// as they are: callers check outputs where they enter the plant.
void propagate(const NetworkSpec& spec, const Parameters& p, const Eigen::Ref<const Eigen::VectorXd>& inputs,
               PropagationState& state);

// f and its derivative expressed through the value f(x), which the history stores so that
// the backward pass evaluates no transcendental function.
inline double activation_derivative_from_value(Activation a, double fx) {
  return a == Activation::kTanh ? 1.0 - fx * fx : fx * (1.0 - fx);
}

}  // namespace robian
