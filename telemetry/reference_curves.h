// What the learning-curve widget draws under the learned curve: plain data, computed by the
// runtime (runtime/references.h), read by the widgets without the runtime.
#pragma once

#include <array>
#include <vector>

namespace robian {

// RMS force per window of the learning stage, per axis, of none, the reflex and the oracle on the
// learning schedule (runtime/references.h computes them).
struct ReferenceCurves {
  std::vector<double> t;  // end of each window, from the learning stage's start (s)
  std::array<std::vector<double>, 3> none, reflex, oracle;
};

}  // namespace robian
