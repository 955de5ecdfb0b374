// The reflex reference in the experiment: on the steering schedule, closed-loop on the ODE
// torso, against a grid of admittance controllers (the hand-built family it is meant to
// bound), on both scenarios.
#include <gtest/gtest.h>

#include <array>

#include "reference/reflex.h"
#include "runtime/experiment.h"
#include "runtime/references.h"

namespace robian {
namespace {

class ReflexOnSteering : public testing::TestWithParam<const char*> {};

TEST_P(ReflexOnSteering, BeatsAllButTheHeaviestAdmittanceLawsOfAGrid) {
  const ExperimentConfig c = load_experiment(std::string(ROBIAN_RESOURCES) + "/experiments/" + GetParam());
  const References refs = run_references(c);
  ASSERT_TRUE(refs.reflex_design.certified());
  ASSERT_TRUE(refs.oracle_certified);
  const TorsoConfig torso = experiment_torso(c);
  // Measured (seed 1): on each axis at most 2 of the 27 laws beat the reflex on the steering
  // schedule, each with a 6 kg virtual mass (the slow, heavy laws outside its 0.5 s class; on
  // the learning schedule it is optimal in its class, certified). The claim "beats every law"
  // of the issue does not hold; the test holds what was measured, and fails if more laws win.
  std::array<int, 3> beaten{}, laws{};
  for (double mass : {1.0, 2.5, 6.0})
    for (double damping : {5.0, 20.0, 60.0})
      for (double stiffness : {20.0, 100.0, 400.0}) {
        const Admittance law{mass, damping, stiffness};
        AdmittanceController admittance(torso, c.schedule.sensor_per_propagation, {law, law, law});
        const ForceFigures f =
            run_on_steering(c, torso, [&](const Measurement& m) { return admittance.command(m); });
        for (int axis : {0, 2}) {
          ++laws[axis];
          if (refs.reflex.rms[axis] < f.rms[axis])
            ++beaten[axis];
          else
            EXPECT_EQ(mass, 6.0) << GetParam() << " axis " << axis << ": the law M " << mass << " B "
                                 << damping << " K " << stiffness << " beats the reflex: " << f.rms[axis]
                                 << " N against " << refs.reflex.rms[axis] << " N";
        }
      }
  for (int axis : {0, 2}) {
    EXPECT_EQ(laws[axis], 27);
    EXPECT_GE(beaten[axis], 25) << GetParam() << " axis " << axis;
  }
  // And it lies between none and the oracle.
  for (int axis : {0, 2}) {
    EXPECT_LT(refs.reflex.rms[axis], refs.none.rms[axis]);
    EXPECT_GT(refs.reflex.rms[axis], refs.oracle.rms[axis]);
  }
}

INSTANTIATE_TEST_SUITE_P(BothScenarios, ReflexOnSteering, testing::Values("paper.json", "paper-small.json"),
                         [](const auto& param_info) {
                           return std::string(param_info.param) == "paper.json" ? "default" : "small";
                         });

}  // namespace
}  // namespace robian
