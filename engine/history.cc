#include "engine/history.h"

#include <stdexcept>

#include "engine/format.h"

namespace robian {

History::History(const NetworkSpec& spec, int capacity) {
  if (capacity < 1) throw std::invalid_argument(cat("history capacity must be >= 1, got ", capacity));
  y_prev_.setZero(spec.size(), capacity);
  f_.setZero(spec.topology.driven(), capacity);
  errors_.setZero(spec.topology.outputs, capacity);
  version_.assign(static_cast<std::size_t>(capacity), 0);
}

void History::push(const Eigen::Ref<const Eigen::VectorXd>& y_prev,
                   const Eigen::Ref<const Eigen::VectorXd>& f,
                   const Eigen::Ref<const Eigen::VectorXd>& errors, std::uint64_t version) {
  y_prev_.col(next_) = y_prev;
  f_.col(next_) = f;
  errors_.col(next_) = errors;
  version_[next_] = version;
  next_ = (next_ + 1) % capacity();
  if (count_ < capacity()) ++count_;
}

}  // namespace robian
