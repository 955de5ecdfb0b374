// The loop's command delay identified from a plant's response (engine/runtime/identification.h).
#include "engine/runtime/identification.h"

#include <gtest/gtest.h>

#include <stdexcept>

#include "plant/ode_torso.h"

namespace robian {
namespace {

// The stand stage as the experiment runs it: the excitation at every propagation step (10
// physics steps), the encoders read before each, on an ODE torso whose boards see each target
// `delay_steps` late, with its encoders' quantisation and sensor noise.
std::vector<StepSample> excite(TorsoConfig plant, int delay_steps, int steps) {
  plant.command_delay_s = delay_steps * plant.step_s;
  OdeTorso torso(plant);
  std::vector<StepSample> samples;
  for (int k = 0; k < steps; ++k) {
    StepSample s;
    s.step = static_cast<std::uint64_t>(k);
    s.position = torso.measure().encoder;
    const auto e = excitation(s.step, 0.02);
    Command c;
    for (int a = 0; a < 3; ++a) c.target[a] = s.target[a] = e[a] * plant.actuator[a].stroke_m;
    for (int i = 0; i < 10; ++i) torso.advance(c);
    samples.push_back(s);
  }
  return samples;
}

TEST(Identification, RecoversTheDelayOfAnOdeTorsoWithinOneStep) {
  TorsoConfig model;
  model.command_path = CommandPath::kHold;  // every step a tick: each delay has its own response
  model.command_period_s = 0.01;
  for (int delay : {0, 2, 5, 12}) {
    const IdentifiedDelay found = identify_command_delay(model, 10, excite(model, delay, 300), 30);
    EXPECT_EQ(found.steps, delay);
    EXPECT_DOUBLE_EQ(found.delay_s, delay * model.step_s);
    EXPECT_EQ(found.samples, 300u);
    EXPECT_LT(found.fit_rms_m, 2e-5);  // the encoders' resolution (10 um)
    if (delay > 0) {
      EXPECT_GT(found.zero_delay_rms_m, 5.0 * found.fit_rms_m);
    }
  }
}

// The interpolating boards take a target at their tick only: a delay that misses it acts as a
// whole period, and the delay found is the smallest that does the same.
TEST(Identification, AnInterpolatingBoardsDelayIsFoundUpToItsTick) {
  TorsoConfig model;
  model.command_path = CommandPath::kInterpolate;
  model.command_period_s = 0.01;
  const IdentifiedDelay found = identify_command_delay(model, 10, excite(model, 4, 300), 30);
  EXPECT_GE(found.steps, 1);
  EXPECT_LE(found.steps, 10);
  // Measured 60 um: the ODE torso's interpolating path leaves the linear loop a little (its
  // speed feed-forward), beside 1.6 mm of excitation; no delay is more than 5 times worse.
  EXPECT_LT(found.fit_rms_m, 1e-4);
  EXPECT_GT(found.zero_delay_rms_m, 5.0 * found.fit_rms_m);
}

TEST(Identification, UsesTheLongestUnbrokenStretchAndRefusesTooShortOnes) {
  TorsoConfig model;
  model.command_path = CommandPath::kHold;
  auto samples = excite(model, 3, 100);
  for (std::size_t i = 60; i < samples.size(); ++i) samples[i].step += 5;  // a gap (a lost link)
  const IdentifiedDelay found = identify_command_delay(model, 10, samples, 30);
  EXPECT_EQ(found.samples, 60u);
  EXPECT_EQ(found.steps, 3);
  samples.resize(19);
  try {
    (void)identify_command_delay(model, 10, samples, 30);
    FAIL() << "19 samples accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("at least 20"), std::string::npos);
  }
}

TEST(Identification, TheExcitationIsBoundedAndDiffersBetweenAxes) {
  int switches = 0, differ = 0;
  for (std::uint64_t k = 0; k < 1000; ++k) {
    const auto e = excitation(k, 0.02);
    for (double v : e) EXPECT_EQ(std::abs(v), 0.02);
    if (k > 0 && excitation(k - 1, 0.02)[0] != e[0]) ++switches;
    differ += e[0] != e[1];
  }
  EXPECT_GT(switches, 30);  // of at most 99
  EXPECT_GT(differ, 300);
}

}  // namespace
}  // namespace robian
