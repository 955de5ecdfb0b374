#include "engine/history.h"

#include <algorithm>
#include <stdexcept>

#include "base/format.h"

namespace robian {

History::History(const NetworkSpec& spec, int capacity) {
  if (capacity < 1) throw std::invalid_argument(cat("history capacity must be >= 1, got ", capacity));
  y_prev_.setZero(spec.size(), capacity);
  driven_ = spec.topology.driven();
  f_.setZero(padded(driven_), capacity);
  errors_.setZero(spec.topology.outputs, capacity);
  version_.assign(static_cast<std::size_t>(capacity), 0);
}

void History::push(const Eigen::Ref<const Eigen::VectorXd>& y_prev,
                   const Eigen::Ref<const Eigen::VectorXd>& f,
                   const Eigen::Ref<const Eigen::VectorXd>& errors, std::uint64_t version) {
  y_prev_.col(next_) = y_prev;
  f_.col(next_).head(driven_) = f;
  errors_.col(next_) = errors;
  version_[next_] = version;
  next_ = (next_ + 1) % capacity();
  if (count_ < capacity()) ++count_;
}

void History::copy_newest(int count, Eigen::MatrixXd& y_prev, Eigen::MatrixXd& f, Eigen::MatrixXd& errors,
                          std::uint64_t* versions) const {
  // The entries occupy slots [first, first + count) modulo the capacity; a run of whole
  // columns of a column-major matrix is one contiguous block.
  const int first = (next_ - count + capacity()) % capacity();
  const int head = std::min(count, capacity() - first);  // before the wrap
  auto copy = [&](int from, int to, int columns) {
    auto columns_of = [&](const Eigen::MatrixXd& src, Eigen::MatrixXd& dst) {
      std::copy_n(src.data() + from * src.rows(), columns * src.rows(), dst.data() + to * dst.rows());
    };
    columns_of(y_prev_, y_prev);
    columns_of(f_, f);
    columns_of(errors_, errors);
    std::copy_n(version_.data() + from, columns, versions + to);
  };
  copy(first, 0, head);
  if (head < count) copy(0, head, count - head);
}

}  // namespace robian
