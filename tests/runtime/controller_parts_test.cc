// The fallback guard as a part (runtime/controller_parts.h): windows judged against no control's
// cost, the best set kept, a revert, and a revert that does not help holding at neutral. The
// oscillation watch: a loop's own oscillation probed and tripped, a plant's own shaking released,
// pushes never probed.
#include "runtime/controller_parts.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "runtime/experiment.h"

namespace robian {
namespace {

struct GuardRig {
  ExperimentConfig experiment = load_experiment(std::string(ROBIAN_RESOURCES) + "/experiments/improved.json");
  ControllerConfig config = controller_config(experiment, ErrorMode::kClosedLoop);
  Parameters initial = initial_parameters(config.spec, experiment.init, 1);
  FallbackGuard guard{config, initial};
  int window = static_cast<int>(std::lround(config.guard_window_s / config.spec.dt));

  // One window of steps whose cost is `ratio` times no control's (1 N of estimated pushes per
  // axis, above the judging floor), learnt with `current`.
  FallbackGuard::Judged window_at(double ratio, const Parameters& current) {
    const double none = 1.0 / (config.force_scale_N * config.force_scale_N);
    FallbackGuard::Judged last;
    for (int k = 0; k < window; ++k) {
      const FallbackGuard::Judged j = guard.add(
          {ratio * none, ratio * none, ratio * none, none, none, none, none, none, none}, current, false);
      if (j.judged) last = j;
    }
    return last;
  }
};

TEST(FallbackGuard, KeepsTheBestSetAndRevertsToIt) {
  GuardRig rig;
  ASSERT_GT(rig.config.guard_window_s, 0.0);
  Parameters good = rig.initial, bad = rig.initial;
  good.flat()[0] += 1.0;
  bad.flat()[0] += 2.0;
  const FallbackGuard::Judged first = rig.window_at(0.6, good);
  EXPECT_TRUE(first.judged);
  EXPECT_TRUE(first.new_best);
  EXPECT_NEAR(first.ratio, 0.6, 1e-9);
  EXPECT_EQ(rig.guard.take(), FallbackGuard::Verdict::kNone);
  rig.window_at(2.0, bad);  // above revert_above (1.5)
  EXPECT_EQ(rig.guard.take(), FallbackGuard::Verdict::kRevert);
  EXPECT_EQ(rig.guard.best().flat(), good.flat());
  // The best set within the limit again: the next bad window reverts again.
  rig.window_at(0.9, good);
  rig.window_at(2.0, bad);
  EXPECT_EQ(rig.guard.take(), FallbackGuard::Verdict::kRevert);
}

// A robot rocking on its soles can keep a limit cycle going whatever the set: a revert that the
// next judged window finds still above the limit holds at neutral.
TEST(FallbackGuard, ARevertThatDoesNotHelpHoldsAtNeutral) {
  GuardRig rig;
  rig.window_at(0.6, rig.initial);
  rig.window_at(3.0, rig.initial);
  EXPECT_EQ(rig.guard.take(), FallbackGuard::Verdict::kRevert);
  rig.window_at(3.0, rig.guard.best());  // the best set, put back, no better
  EXPECT_EQ(rig.guard.take(), FallbackGuard::Verdict::kHold);
  // A new set (a reset, a load) starts over.
  rig.guard.restart(rig.initial);
  rig.window_at(0.6, rig.initial);
  rig.window_at(3.0, rig.initial);
  EXPECT_EQ(rig.guard.take(), FallbackGuard::Verdict::kRevert);
}

// The watch's trip while learning is the guard's business: the best set back, the window under
// way started again for it, and a second trip with no window within the limit between holds.
TEST(FallbackGuard, AnOscillationRevertsThenHoldsIfTheBestSetOscillatesToo) {
  GuardRig rig;
  Parameters good = rig.initial, bad = rig.initial;
  good.flat()[0] += 1.0;
  bad.flat()[0] += 2.0;
  rig.window_at(0.6, good);
  // Half a window of the bad set's cost, then the watch's trip: the half window is dropped.
  const double none = 1.0 / (rig.config.force_scale_N * rig.config.force_scale_N);
  for (int k = 0; k < rig.window / 2; ++k)
    rig.guard.add({9 * none, 9 * none, 9 * none, none, none, none, none, none, none}, bad, false);
  rig.guard.report_trip();
  EXPECT_EQ(rig.guard.take(), FallbackGuard::Verdict::kRevert);
  EXPECT_EQ(rig.guard.best().flat(), good.flat());
  const FallbackGuard::Judged next = rig.window_at(0.8, good);  // a whole window of the set put back
  EXPECT_NEAR(next.ratio, 0.8, 1e-9);
  EXPECT_EQ(rig.guard.take(), FallbackGuard::Verdict::kNone);
  // It oscillates again after a window within the limit: reverted again; then at once again: hold.
  rig.guard.report_trip();
  EXPECT_EQ(rig.guard.take(), FallbackGuard::Verdict::kRevert);
  rig.guard.report_trip();
  EXPECT_EQ(rig.guard.take(), FallbackGuard::Verdict::kHold);
}

// A retry after a hold: the tried set is the best so far, not yet judged, and the window the
// hold filled starts again (its held steps are not the tried set's).
TEST(FallbackGuard, ARetryTriesTheSetOnAWindowOfItsOwn) {
  GuardRig rig;
  Parameters tried = rig.initial;
  tried.flat()[0] += 1.0;
  rig.window_at(3.0, rig.initial);
  EXPECT_EQ(rig.guard.take(), FallbackGuard::Verdict::kHold);  // nothing within the limit yet
  const double none = 1.0 / (rig.config.force_scale_N * rig.config.force_scale_N);
  for (int k = 0; k < rig.window / 2; ++k)  // half a window held (its cost is none's)
    rig.guard.add({none, none, none, none, none, none, none, none, none}, rig.initial, true);
  rig.guard.retry(tried);
  EXPECT_EQ(rig.guard.best().flat(), tried.flat());
  const FallbackGuard::Judged first = rig.window_at(0.7, tried);  // a whole window of the tried set
  EXPECT_TRUE(first.new_best);
  EXPECT_NEAR(first.ratio, 0.7, 1e-9);
  EXPECT_EQ(rig.guard.take(), FallbackGuard::Verdict::kNone);
  // A bad window after it reverts to it, as after any window within the limit.
  rig.window_at(3.0, rig.initial);
  EXPECT_EQ(rig.guard.take(), FallbackGuard::Verdict::kRevert);
  EXPECT_EQ(rig.guard.best().flat(), tried.flat());
}

struct WatchRig {
  ControllerConfig config = [] {
    ControllerConfig c =
        controller_config(load_experiment(std::string(ROBIAN_RESOURCES) + "/experiments/improved.json"),
                          ErrorMode::kClosedLoop);
    c.oscillation_s = 2.0;
    c.oscillation_N = 1.0;
    return c;
  }();
  OscillationWatch watch{config};
  double dt = config.spec.dt;
  long step = 0;
  struct Seen {
    double first_probe_s = -1, first_verdict_s = -1, second_probe_s = -1;
    OscillationWatch::Action verdict = OscillationWatch::Action::kNone;
    int probes = 0, trips = 0;
  };
  // `seconds` of the force f(t) on X (N), the loop's own part `loop(t)` added unless the watch
  // holds the masses (a probe or `held`).
  template <typename Push, typename Loop>
  Seen run(double seconds, Push push, Loop loop, bool held = false) {
    Seen seen;
    const long steps = std::lround(seconds / dt);
    for (long k = 0; k < steps; ++k, ++step) {
      const double t = static_cast<double>(step) * dt;
      const double f = push(t) + (watch.probing() || held ? 0.0 : loop(t));
      const OscillationWatch::Action a = watch.add({f, 0.0, 0.0}, held);
      if (a == OscillationWatch::Action::kProbe) {
        if (seen.probes == 0) seen.first_probe_s = t;
        if (seen.probes == 1) seen.second_probe_s = t;
        ++seen.probes;
      }
      if ((a == OscillationWatch::Action::kTrip || a == OscillationWatch::Action::kRelease) &&
          seen.first_verdict_s < 0)
        seen.first_verdict_s = t, seen.verdict = a;
      if (a == OscillationWatch::Action::kTrip) ++seen.trips;
    }
    return seen;
  }
};

constexpr double kPi = 3.141592653589793;
double nothing(double) { return 0.0; }
double ten_hertz(double t) { return 5.0 * std::sin(2 * kPi * 10.0 * t); }  // the biped's limit cycle's kind

TEST(OscillationWatch, ALoopThatOscillatesOnItsOwnIsProbedAndTripped) {
  WatchRig rig;
  ASSERT_TRUE(rig.watch.enabled());
  rig.run(1.0, nothing, nothing);  // at rest first
  const WatchRig::Seen seen = rig.run(5.0, nothing, ten_hertz);
  // Four active slices of 0.5 s (the first change after rest included), then a 0.5-s probe.
  EXPECT_NEAR(seen.first_probe_s, 1.0 + 2.0, 0.02);
  EXPECT_EQ(seen.verdict, OscillationWatch::Action::kTrip);
  EXPECT_NEAR(seen.first_verdict_s, seen.first_probe_s + OscillationWatch::kProbe_s, 0.02);
}

TEST(OscillationWatch, ShakingThatGoesOnWithoutTheLoopIsReleasedAndLookedAtTwiceAsLong) {
  WatchRig rig;
  // The plant's own 10 Hz (a person shaking it, a vibration): the probe does not stop it.
  const WatchRig::Seen seen = rig.run(12.0, ten_hertz, nothing);
  EXPECT_EQ(seen.verdict, OscillationWatch::Action::kRelease);
  EXPECT_EQ(seen.trips, 0);
  ASSERT_GE(seen.probes, 2);
  EXPECT_NEAR(seen.first_probe_s, 2.0, 0.02);
  // After a release the next probe needs twice the active time: 4 s of slices after the probe.
  EXPECT_NEAR(seen.second_probe_s, seen.first_verdict_s + 4.0, 0.02);
}

TEST(OscillationWatch, PushesAndTheirRingingAreNeverProbed) {
  WatchRig rig;
  // The learning schedule's densest and strongest: a 20-N F sin^2 push of 0.4 s every second (the
  // shortest gap, 0.6 s), each followed by the biped's rocking, 5.5 Hz damped 0.18, at 5 N.
  const auto push = [](double t) {
    const double in = std::fmod(t, 1.0);
    const double s = in < 0.4 ? std::sin(kPi * in / 0.4) : 0.0;
    const double after = in - 0.4, w = 2 * kPi * 5.5;
    const double ring = after > 0 ? 5.0 * std::exp(-0.18 * w * after) * std::sin(w * after) : 0.0;
    return 20.0 * s * s + ring;
  };
  const WatchRig::Seen seen = rig.run(120.0, push, nothing);
  EXPECT_EQ(seen.probes, 0);
  // The same limit cycle as above is still found among them.
  const WatchRig::Seen cycle = rig.run(10.0, push, ten_hertz);
  EXPECT_GE(cycle.trips, 1);
}

TEST(OscillationWatch, ATransientDyingOnItsOwnIsNotProbed) {
  WatchRig rig;
  // A plant starting up: 80 N of 10 Hz ringing dying with a 0.8-s time constant stays active
  // (changes above 1 N in most periods) for about 3 s, but each slice is smaller than the last.
  const auto dying = [](double t) { return 80.0 * std::exp(-t / 0.8) * std::sin(2 * kPi * 10.0 * t); };
  EXPECT_EQ(rig.run(8.0, dying, nothing).probes, 0);
  // A steady cycle after it is still found.
  EXPECT_EQ(rig.run(5.0, nothing, ten_hertz).trips, 1);
}

TEST(OscillationWatch, HeldMassesAndNonFiniteForcesAreNotJudgedAndZeroTurnsItOff) {
  WatchRig rig;
  EXPECT_EQ(rig.run(10.0, nothing, ten_hertz, /*held=*/true).probes, 0);
  // Held, then running: the watch starts over, and finds the cycle 2 s later.
  const WatchRig::Seen after = rig.run(5.0, nothing, ten_hertz);
  EXPECT_NEAR(after.first_probe_s, 10.0 + 2.0, 0.02);
  // A sensor that gives no number: nothing to judge, never a probe.
  OscillationWatch fresh(rig.config);
  for (int k = 0; k < 1000; ++k)
    EXPECT_EQ(fresh.add({k % 2 ? std::nan("") : 50.0, 0.0, 0.0}, false), OscillationWatch::Action::kNone);
  rig.config.oscillation_s = 0.0;
  OscillationWatch off(rig.config);
  EXPECT_FALSE(off.enabled());
  for (int k = 0; k < 1000; ++k)
    EXPECT_EQ(off.add({k % 2 ? 50.0 : -50.0, 0.0, 0.0}, false), OscillationWatch::Action::kNone);
}

TEST(OscillationWatch, BadSettingsAreRefusedNamingThem) {
  WatchRig rig;
  for (double bad : {-1.0, 0.2, std::nan("")}) {
    ControllerConfig c = rig.config;
    c.oscillation_s = bad;
    try {
      c.validate();
      ADD_FAILURE() << "oscillation_s " << bad << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("oscillation_s"), std::string::npos) << e.what();
    }
  }
  for (double bad : {0.0, -1.0, std::numeric_limits<double>::infinity()}) {
    ControllerConfig c = rig.config;
    c.oscillation_N = bad;
    try {
      c.validate();
      ADD_FAILURE() << "oscillation_N " << bad << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("oscillation_N"), std::string::npos) << e.what();
    }
  }
}

// The sensor ratio lives in the schedule alone; the controller takes it from its period and its
// model's physics step, and refuses a period that is no whole number of steps.
TEST(ControllerConfig, TheSensorRatioIsItsPeriodOverItsModelsStep) {
  const ExperimentConfig c = load_experiment(std::string(ROBIAN_RESOURCES) + "/experiments/improved.json");
  ControllerConfig k = controller_config(c, ErrorMode::kClosedLoop);
  EXPECT_EQ(k.sensor_steps_per_propagation(), c.schedule.sensor_per_propagation);
  k.spec.dt = 0.02;
  EXPECT_EQ(k.sensor_steps_per_propagation(), 20);
  EXPECT_NO_THROW(k.validate());
  for (double bad : {0.0105, 0.0004}) {
    k.spec.dt = bad;
    try {
      k.validate();
      ADD_FAILURE() << "a period of " << bad << " s accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("whole number"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace robian
