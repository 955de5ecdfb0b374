#include "engine/ctrnn.h"

#include <cmath>
#include <random>
#include <stdexcept>

#include "base/enum_names.h"
#include "base/format.h"

namespace robian {

constexpr EnumNames<Activation, 3> kActivations{
    "activation",
    {{{Activation::kTanh, "tanh"}, {Activation::kLogistic, "logistic"}, {Activation::kLogistic, "sigmoid"}}}};
std::string_view to_string(Activation activation) { return kActivations.name(activation); }
Activation parse_activation(std::string_view name) { return kActivations.parse(name); }

void NetworkSpec::validate() const {
  const Topology& t = topology;
  if (t.inputs < 0) throw std::invalid_argument(cat("inputs must be >= 0, got ", t.inputs));
  if (t.hidden < 0) throw std::invalid_argument(cat("hidden must be >= 0, got ", t.hidden));
  if (t.outputs < 1) throw std::invalid_argument(cat("outputs must be >= 1, got ", t.outputs));
  constexpr int kMaxNeurons = 4096;  // n^2 doubles per parameter set: keep files and RAM sane
  if (t.size() > kMaxNeurons)
    throw std::invalid_argument(cat("network has ", t.size(), " neurons, at most ", kMaxNeurons));
  if (!(std::isfinite(dt) && dt > 0.0)) throw std::invalid_argument(cat("dt must be > 0, got ", dt));
}

Parameters::Parameters(int n) : n_(n), flat_(Eigen::VectorXd::Zero(n * n + 2 * n)) {}

void validate_parameters(const NetworkSpec& spec, const Parameters& p) {
  const int n = spec.size();
  if (p.neurons() != n)
    throw std::invalid_argument(cat("parameters are for ", p.neurons(), " neurons, network has ", n));
  const auto w = p.weights();
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i)
      if (!std::isfinite(w(i, j)))
        throw std::invalid_argument(cat("weights[", i, "][", j, "] is not finite: ", w(i, j)));
  for (int j = 0; j < n; ++j) {
    if (!std::isfinite(p.bias()[j]))
      throw std::invalid_argument(cat("bias[", j, "] is not finite: ", p.bias()[j]));
    if (!std::isfinite(p.tau()[j]))
      throw std::invalid_argument(cat("tau[", j, "] is not finite: ", p.tau()[j]));
    if (j >= spec.topology.inputs && !(p.tau()[j] >= spec.dt))
      throw std::invalid_argument(
          cat("tau[", j, "] = ", p.tau()[j], " is below dt = ", spec.dt, " (S_j = dt/T_j must be <= 1)"));
  }
}

void InitRanges::validate(double dt) const {
  auto check = [](const char* what, double lo, double hi) {
    if (!(std::isfinite(lo) && std::isfinite(hi) && lo <= hi))
      throw std::invalid_argument(cat(what, " range [", lo, ", ", hi, "] is not a finite interval"));
  };
  check("weight", weight_min, weight_max);
  check("bias", bias_min, bias_max);
  if (!(std::isfinite(gain) && gain >= 0.0))
    throw std::invalid_argument(cat("gain must be >= 0, got ", gain));
  if (!(std::isfinite(tau_max) && tau_max > dt))
    throw std::invalid_argument(cat("tau_max must be > dt = ", dt, ", got ", tau_max));
  if (!(std::isfinite(tau_min) && tau_min >= 0.0 && tau_min <= tau_max))
    throw std::invalid_argument(cat("tau_min must be in [0, tau_max = ", tau_max, "], got ", tau_min));
}

constexpr EnumNames<InitRule, 2> kInitRules{"initialisation rule",
                                            {{{InitRule::kTable3, "table3"}, {InitRule::kScaled, "scaled"}}}};
std::string_view to_string(InitRule rule) { return kInitRules.name(rule); }
InitRule parse_init_rule(std::string_view name) { return kInitRules.parse(name); }

namespace {
// Uniform in [0, 1) from the top 53 bits: the same on every platform, unlike
// std::uniform_real_distribution whose algorithm is implementation-defined.
double unit_uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }
}  // namespace

Parameters initial_parameters(const NetworkSpec& spec, const InitRanges& ranges, std::uint64_t seed) {
  spec.validate();
  ranges.validate(spec.dt);
  const int n = spec.size();
  const int k = spec.topology.inputs;
  std::mt19937_64 rng(seed);
  auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * unit_uniform(rng); };

  const bool scaled = ranges.rule == InitRule::kScaled;
  const double spread = ranges.gain / std::sqrt(static_cast<double>(n));
  const double w_lo = scaled ? -spread : ranges.weight_min, w_hi = scaled ? spread : ranges.weight_max;
  const double tau_lo = std::max(ranges.tau_min, spec.dt);
  Parameters p(n);
  auto w = p.weights();
  for (int j = k; j < n; ++j)
    for (int i = 0; i < n; ++i) w(i, j) = uniform(w_lo, w_hi);
  for (int j = 0; j < n; ++j) {
    if (j < k) {
      p.tau()[j] = spec.dt;
      continue;
    }
    p.bias()[j] = uniform(ranges.bias_min, ranges.bias_max);
    // ]tau_lo, tau_max]: 1 - u lies in ]0, 1].
    const double u = 1.0 - unit_uniform(rng);
    p.tau()[j] =
        scaled ? tau_lo * std::pow(ranges.tau_max / tau_lo, u) : tau_lo + (ranges.tau_max - tau_lo) * u;
  }
  return p;
}

PropagationState::PropagationState(const NetworkSpec& spec)
    : y(Eigen::VectorXd::Zero(spec.size())),
      y_prev(Eigen::VectorXd::Zero(spec.size())),
      f(Eigen::VectorXd::Zero(spec.topology.driven())) {}

void propagate(const NetworkSpec& spec, const Parameters& p, const Eigen::Ref<const Eigen::VectorXd>& inputs,
               PropagationState& state) {
  const int n = spec.size();
  const int k = spec.topology.inputs;
  const int d = spec.topology.driven();
  // Local maps: the compiler then knows no store below moves the vectors' buffers.
  Eigen::Map<Eigen::VectorXd> y(state.y.data(), n);
  Eigen::Map<Eigen::ArrayXd> f(state.f.data(), d);
  const Eigen::Map<const Eigen::MatrixXd> w(p.flat().data(), n, n);
  const double* b = p.flat().data() + n * n;
  const Eigen::Map<const Eigen::ArrayXd> tau(p.flat().data() + n * n + n + k, d);

  y.head(k) = inputs;
  Eigen::Map<Eigen::VectorXd>(state.y_prev.data(), n) = y;

  // eq. 6: x_j = sum_i w_ij y_i + b_j. Column j of W holds neuron j's incoming weights, so
  // each x_j is one contiguous dot product.
  for (int j = 0; j < d; ++j) f[j] = w.col(k + j).dot(y) + b[k + j];
  // f(x), both through one exponential: Eigen vectorises exp for double but not tanh.
  // tanh(x) = 1 - 2 / (exp(2x) + 1) is exact to a few ulp of 1, and saturates cleanly.
  if (spec.activation == Activation::kTanh)
    f = 1.0 - 2.0 / ((2.0 * f).exp() + 1.0);
  else
    f = 1.0 / (1.0 + (-f).exp());

  // eq. 8 with S_j = dt / T_j (eq. 7).
  const auto s = spec.dt / tau;
  y.tail(d).array() = s * f + (1.0 - s) * y.tail(d).array();
}

}  // namespace robian
