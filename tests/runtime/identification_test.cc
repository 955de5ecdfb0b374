// The loop's command delay identified from a plant's response (runtime/identification.h).
#include "runtime/identification.h"

#include <gtest/gtest.h>

#include <stdexcept>

#include "plant/biped_config.h"
#include "plant/linear_loop.h"
#include "plant/ode_torso.h"

namespace robian {
namespace {

// The stand stage as the experiment runs it: the excitation at every propagation step (10
// physics steps), the encoders read before each, on a simulated plant (excite: an ODE torso
// whose boards see each target `delay_steps` late), with its encoders' quantisation and sensor
// noise; each sample's force is the mean over the period before it, as P's is.
std::vector<StepSample> excite_plant(SimulatedPlant& plant, const TorsoConfig& torso, int steps) {
  std::vector<StepSample> samples;
  std::array<double, 3> force{};
  for (int k = 0; k < steps; ++k) {
    StepSample s;
    s.step = static_cast<std::uint64_t>(k);
    s.position = plant.measure().encoder;
    s.force = force;
    const auto e = excitation(s.step, 0.02);
    Command c;
    for (int a = 0; a < 3; ++a) c.target[a] = s.target[a] = e[a] * torso.actuator[a].stroke_m;
    force = {};
    for (int i = 0; i < 10; ++i) {
      plant.advance(c);
      for (int a = 0; a < 3; ++a) force[a] += plant.measure().wrench.force[a] / 10.0;
    }
    samples.push_back(s);
  }
  return samples;
}

std::vector<StepSample> excite(TorsoConfig plant, int delay_steps, int steps) {
  plant.command_delay_s = delay_steps * plant.step_s;
  OdeTorso torso(plant);
  return excite_plant(torso, plant, steps);
}

// A plant 30 % off its torso file (moving masses x1.3, the trunk lighter by as much; loop
// bandwidth x0.7) behind a 3-step delay: identify_loop finds the delay, the bandwidth factor on
// its grid and the mass factor within 3 %, and the identified loop predicts the forces far
// better than the file's.
TEST(Identification, RecoversTheLoopsBandwidthAndMassOfAPlantOffItsFile) {
  TorsoConfig model;
  model.command_path = CommandPath::kHold;
  model.command_period_s = 0.01;
  TorsoConfig plant = model;
  double added = 0.0;
  for (int a = 0; a < 3; ++a) {
    added += 0.3 * plant.mass[a];
    plant.mass[a] *= 1.3;
    plant.actuator[a].bandwidth_hz *= 0.7;
  }
  plant.m1 -= added;
  const IdentifiedDelay found = identify_command_delay(model, 10, excite(plant, 3, 300), 30, true);
  EXPECT_TRUE(found.loop);
  EXPECT_EQ(found.steps, 3);
  for (int a = 0; a < 3; ++a) {
    EXPECT_DOUBLE_EQ(found.bandwidth_scale[a], 0.7) << "axis " << a;
    EXPECT_NEAR(found.mass_scale[a], 1.3, 0.04) << "axis " << a;
  }
  EXPECT_LT(found.fit_rms_m, 2e-5);
  EXPECT_LT(found.force_fit_rms_N, 0.2 * found.file_force_rms_N);
  // The plant the file describes: factors of 1.
  const IdentifiedDelay exact = identify_command_delay(model, 10, excite(model, 3, 300), 30, true);
  for (int a = 0; a < 3; ++a) {
    EXPECT_DOUBLE_EQ(exact.bandwidth_scale[a], 1.0) << "axis " << a;
    EXPECT_NEAR(exact.mass_scale[a], 1.0, 0.03) << "axis " << a;
  }
  // Without `loop`, the file's loop: factors of 1 whatever the plant.
  const IdentifiedDelay delay_only = identify_command_delay(model, 10, excite(plant, 3, 300), 30);
  EXPECT_FALSE(delay_only.loop);
  EXPECT_EQ(delay_only.bandwidth_scale, (std::array<double, 3>{1.0, 1.0, 1.0}));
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

// A robot standing on its soles rocks when its masses move: the sensor feels the trunk carried
// by the rocking base, which the bolted trunk's loop cannot explain (its mass factor then hits
// its bound). identify_loop finds the rocking as a base mode on X and Z (measured on the shipped
// biped's stand stage: 5.6 and 5.9 Hz, damping 0.17 and 0.19, gains -0.76 and -0.74), the
// masses' factors back near 1,
// and a loop that explains the force far better; none on the bolted trunk.
TEST(Identification, FindsTheRockingOfABipedAsABaseModeAndNoneOnTheBoltedTrunk) {
  PlantConfig biped = load_plant_config(std::string(ROBIAN_RESOURCES) + "/plant/robian-biped.json");
  biped.torso.command_period_s = 0.01;
  const std::unique_ptr<SimulatedPlant> robot = make_plant(biped);
  const IdentifiedDelay found =
      identify_command_delay(biped.torso, 10, excite_plant(*robot, biped.torso, 400), 30, true);
  for (int a : {0, 2}) {
    const BaseMode& b = found.base_mode[a];
    EXPECT_GT(b.frequency_hz, 4.0) << "axis " << a;
    EXPECT_LT(b.frequency_hz, 8.0) << "axis " << a;
    EXPECT_LT(b.gain, -0.3) << "axis " << a;  // the base moves against the mass
    EXPECT_GT(b.gain, -1.0) << "axis " << a;
    EXPECT_NEAR(found.mass_scale[a], 1.0, 0.1) << "axis " << a;
  }
  EXPECT_LT(found.force_fit_rms_N, 0.15 * found.file_force_rms_N);
  // The bolted trunk: its loop explains its force, nothing is left for a base.
  TorsoConfig torso = biped.torso;
  const std::unique_ptr<SimulatedPlant> bolted = make_plant(PlantConfig{torso, std::nullopt});
  const IdentifiedDelay none = identify_command_delay(torso, 10, excite_plant(*bolted, torso, 400), 30, true);
  for (int a = 0; a < 3; ++a) EXPECT_EQ(none.base_mode[a].gain, 0.0) << "axis " << a;
  EXPECT_LT(none.force_fit_rms_N, kBaseMinResidual_N);
}

// The loop model with a base mode rings at the mode's frequency after a target step, and without
// one is the plain loop, bit for bit.
TEST(Identification, ALoopWithABaseModeRingsAtItsFrequency) {
  TorsoConfig t;
  t.command_path = CommandPath::kHold;
  LinearAxisLoop plain(t, 0);
  t.base_mode[0] = BaseMode{-0.8, 5.0, 0.05};
  LinearAxisLoop rocking(t, 0);
  LinearAxisLoop zero_gain((t.base_mode[0].gain = 0.0, t), 0);
  int crossings = 0;
  double last = 0.0;
  for (int k = 0; k < 2000; ++k) {
    const double f = plain.step(0.01);
    EXPECT_EQ(zero_gain.step(0.01), f);
    const double r = rocking.step(0.01) - f;
    if (k > 300 && (r > 0) != (last > 0)) ++crossings;  // after the loop has settled: the mode alone
    last = r;
  }
  EXPECT_NEAR(crossings / 2.0 / 1.7, 5.0, 0.6);  // 1.7 s of ringing at 5 Hz
}

}  // namespace
}  // namespace robian
