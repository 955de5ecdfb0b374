#include "engine/paper_loops.h"

#include <cmath>
#include <stdexcept>

namespace robian {

PaperLoopsCtrnn::PaperLoopsCtrnn(const NetworkSpec& spec, const Parameters& parameters, int window)
    : spec_(spec), p_(parameters), window_(window), n_(spec.size()), k_(spec.topology.inputs) {
  if (window < 1) throw std::invalid_argument("window must be >= 1");
  const auto cells = static_cast<std::size_t>(window) * n_;
  y_.assign(n_, 0.0);
  y_prev_.assign(cells, 0.0);
  x_.assign(cells, 0.0);
  e_.assign(cells, 0.0);
  z_.assign(cells, 0.0);
  gradient_ = Parameters(n_);
}

double PaperLoopsCtrnn::f(double x) const {
  return spec_.activation == Activation::kTanh ? std::tanh(x) : 1.0 / (1.0 + std::exp(-x));
}

double PaperLoopsCtrnn::fprime(double x) const {
  const double fx = f(x);
  return spec_.activation == Activation::kTanh ? 1.0 - fx * fx : fx * (1.0 - fx);
}

void PaperLoopsCtrnn::step(const double* inputs, const double* errors) {
  const double dt = spec_.dt;
  const int first_out = spec_.topology.first_output();
  newest_ = (newest_ + 1) % window_;
  if (stored_ < window_) ++stored_;
  double* yp = &y_prev_[newest_ * n_];
  double* xs = &x_[newest_ * n_];
  double* es = &e_[newest_ * n_];
  for (int i = 0; i < k_; ++i) y_[i] = inputs[i];
  for (int i = 0; i < n_; ++i) yp[i] = y_[i];
  for (int j = k_; j < n_; ++j) {
    double x = p_.bias()[j];  // eq. 6
    for (int i = 0; i < n_; ++i) x += p_.weights()(i, j) * yp[i];
    xs[j] = x;
  }
  for (int j = k_; j < n_; ++j) {
    const double s = dt / p_.tau()[j];         // eq. 7
    y_[j] = s * f(xs[j]) + (1.0 - s) * yp[j];  // eq. 8
  }
  for (int j = 0; j < n_; ++j) es[j] = j >= first_out ? errors[j - first_out] : 0.0;
}

void PaperLoopsCtrnn::compute_gradient() {
  if (stored_ < window_) throw std::logic_error("not enough stored steps");
  const double dt = spec_.dt;
  const int first_out = spec_.topology.first_output();
  auto slot = [&](int age) { return (newest_ - age + window_) % window_; };

  // Back-propagated costs, newest to oldest (eq. 16).
  for (int age = 0; age < window_; ++age) {
    const int t = slot(age);
    for (int j = k_; j < n_; ++j) {
      double zj = e_[t * n_ + j] * dt;  // Z^2 (B2)
      if (age > 0) {
        const int later = slot(age - 1);
        for (int k = k_; k < n_; ++k)  // Z^1 (B1)
          zj += z_[later * n_ + k] * (dt / p_.tau()[k]) * fprime(x_[later * n_ + k]) * p_.weights()(j, k);
        zj += z_[later * n_ + j] * (1.0 - dt / p_.tau()[j]);  // Z^3 (B3)
      }
      z_[t * n_ + j] = zj;
    }
  }

  // Gradient components (eq. 12-14) and the window's cost (eq. 9).
  gradient_.flat().setZero();
  loss_ = 0.0;
  for (int age = 0; age < window_; ++age) {
    const int t = slot(age);
    for (int k = k_; k < n_; ++k) {
      const double s = dt / p_.tau()[k];
      const double zk = z_[t * n_ + k];
      const double xk = x_[t * n_ + k];
      for (int j = 0; j < n_; ++j) gradient_.weights()(j, k) += s * zk * fprime(xk) * y_prev_[t * n_ + j];
      gradient_.bias()[k] += s * zk * fprime(xk);
      gradient_.tau()[k] += -s * s / dt * zk * (f(xk) - y_prev_[t * n_ + k]);
      if (k >= first_out) loss_ += dt * e_[t * n_ + k] * (s * f(xk) + (1.0 - s) * y_prev_[t * n_ + k]);
    }
  }
}

void PaperLoopsCtrnn::learn(double eta) {
  compute_gradient();
  for (int i = 0; i < p_.flat().size(); ++i) p_.flat()[i] -= eta * gradient_.flat()[i];
  for (int j = k_; j < n_; ++j)
    if (p_.tau()[j] < spec_.dt) p_.tau()[j] = spec_.dt;
}

}  // namespace robian
