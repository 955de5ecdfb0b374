// The stored states of the propagation, from which the learner takes its temporal
// photograph (§5.2, stage A).
//
// One entry per propagation step t holds what the backward pass needs and nothing else:
//   y_prev  the state eq. 6 summed over (all n neurons, inputs clamped),
//   f       f(x_j) of the driven neurons,
//   e       the errors injected on the outputs for the outputs this step produced,
//   version the parameter set that produced the step.
// Fixed capacity, preallocated; push() allocates nothing and overwrites the oldest entry.
// Not thread-safe: the real-time engine wraps it in its own publication scheme.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "engine/ctrnn.h"

namespace robian {

class History {
 public:
  // The f columns are padded with zero rows to a multiple of kLanes, so that the learner's
  // loops over neurons run in whole SIMD blocks with no remainder.
  static constexpr int kLanes = 8;
  static int padded(int rows) { return (rows + kLanes - 1) / kLanes * kLanes; }

  History(const NetworkSpec& spec, int capacity);

  void push(const Eigen::Ref<const Eigen::VectorXd>& y_prev, const Eigen::Ref<const Eigen::VectorXd>& f,
            const Eigen::Ref<const Eigen::VectorXd>& errors, std::uint64_t version);
  void clear() {
    count_ = 0;
    next_ = 0;
  }

  int capacity() const { return static_cast<int>(version_.size()); }
  int size() const { return count_; }

  // Entry age 0 is the newest, age size()-1 the oldest.
  auto y_prev(int age) const { return y_prev_.col(slot(age)); }
  auto f(int age) const { return f_.col(slot(age)).head(driven_); }
  auto errors(int age) const { return errors_.col(slot(age)); }
  std::uint64_t version(int age) const { return version_[slot(age)]; }

  // Copies the newest `count` entries, oldest first, into the first `count` columns of the
  // outputs, which must have this history's row counts (f padded) and at least `count` columns (at
  // most two contiguous copies per matrix). Requires count <= size(). Allocation-free.
  void copy_newest(int count, Eigen::MatrixXd& y_prev, Eigen::MatrixXd& f, Eigen::MatrixXd& errors,
                   std::uint64_t* versions) const;

 private:
  int slot(int age) const { return (next_ - 1 - age + capacity()) % capacity(); }

  Eigen::MatrixXd y_prev_;  // n x capacity
  Eigen::MatrixXd f_;       // padded(driven) x capacity, padding rows zero
  int driven_ = 0;
  Eigen::MatrixXd errors_;  // outputs x capacity
  std::vector<std::uint64_t> version_;
  int next_ = 0;   // slot the next push writes
  int count_ = 0;  // valid entries
};

}  // namespace robian
