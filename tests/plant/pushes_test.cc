#include "plant/pushes.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "engine/network_file.h"

namespace robian {
namespace {

const std::string kLearning = std::string(ROBIAN_RESOURCES) + "/pushes/paper-learning-small.json";

TEST(PushSchedule, PaperScheduleIsSeededBoundedAndOrdered) {
  const PushScheduleConfig config = load_push_schedule(kLearning);
  const PushSchedule a(config), b(config);
  ASSERT_GT(a.pushes().size(), 20u);
  ASSERT_EQ(a.pushes().size(), b.pushes().size());
  for (std::size_t i = 0; i < a.pushes().size(); ++i) {
    EXPECT_EQ(a.pushes()[i].start_s, b.pushes()[i].start_s);
    EXPECT_EQ(a.pushes()[i].force_N, b.pushes()[i].force_N);
  }
  // X first, then Z, then Y, as the phases say; amplitudes within range and the toppling limit.
  EXPECT_EQ(a.pushes()[0].axis, Axis::kX);
  EXPECT_EQ(a.pushes()[8].axis, Axis::kZ);
  EXPECT_EQ(a.pushes()[16].axis, Axis::kY);
  int pulls = 0;
  double previous_end = config.start_s;
  for (const Push& p : a.pushes()) {
    EXPECT_LE(std::abs(p.force_N), config.toppling_limit_N);
    EXPECT_GE(std::abs(p.force_N), p.axis == Axis::kY ? 4.0 : 6.0);
    EXPECT_GE(p.start_s, previous_end + 0.6 - 1e-12);  // a quiet gap before each push
    EXPECT_LE(p.end_s(), config.length_s);
    previous_end = p.end_s();
    pulls += p.force_N < 0;
  }
  EXPECT_GT(pulls, 3);
  EXPECT_LT(pulls, static_cast<int>(a.pushes().size()) - 3);

  PushScheduleConfig other = config;
  other.seed = 2;
  EXPECT_NE(PushSchedule(other).pushes()[0].force_N, a.pushes()[0].force_N);
}

TEST(PushSchedule, ForceAtFollowsThePushesAndLiveCalls) {
  PushScheduleConfig c;
  c.start_s = 1.0;
  c.length_s = 100.0;
  c.phases = {PushPhase{Axis::kZ, 2, {10, 10}, {0.5, 0.5}, {1.0, 1.0}, 0.0}};
  PushSchedule s(c);
  ASSERT_GE(s.pushes().size(), 2u);
  EXPECT_EQ(s.force_at(0.5)[2], 0.0);
  EXPECT_EQ(s.force_at(2.2)[2], 10.0);  // first push: 2.0 to 2.5
  EXPECT_EQ(s.force_at(2.6)[2], 0.0);
  EXPECT_TRUE(s.push_now(Axis::kX, -15.0, 0.3, 2.6));
  EXPECT_EQ(s.force_at(2.7)[0], -15.0);
  EXPECT_EQ(s.force_at(3.0)[0], 0.0);   // expired
  EXPECT_EQ(s.force_at(3.6)[2], 10.0);  // second push: 3.5 to 4.0
  EXPECT_EQ(s.force_at(2.2)[2], 10.0);  // time going back still answers right
  EXPECT_FALSE(s.push_now(Axis::kX, NAN, 0.3, 3.0));
  EXPECT_FALSE(s.push_now(Axis::kX, 5.0, 0.0, 3.0));
  for (int i = 0; i < PushSchedule::kMaxLive; ++i) EXPECT_TRUE(s.push_now(Axis::kY, 1.0, 10.0, 4.0));
  EXPECT_FALSE(s.push_now(Axis::kY, 1.0, 10.0, 4.0));
  EXPECT_EQ(s.force_at(5.0)[1], PushSchedule::kMaxLive * 1.0);
}

std::string schedule_error(const std::string& from, const std::string& to) {
  std::ifstream in(kLearning);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
  const auto path =
      std::filesystem::temp_directory_path() / ("robian-pushes-" + std::to_string(::getpid()) + ".json");
  std::ofstream(path) << text;
  try {
    load_push_schedule(path);
  } catch (const FileError& e) {
    std::filesystem::remove(path);
    return e.what();
  }
  std::filesystem::remove(path);
  ADD_FAILURE() << "accepted " << to;
  return {};
}

TEST(PushScheduleFile, BadValuesAreNamed) {
  EXPECT_NE(schedule_error("\"axis\": \"z\"", "\"axis\": \"w\"").find("phases[1].axis: unknown axis \"w\""),
            std::string::npos);
  EXPECT_NE(schedule_error("\"amplitude_N\": [6.0, 20.0]", "\"amplitude_N\": [6.0, 60.0]")
                .find("phases[0].amplitude_N: max 60 N exceeds toppling_limit_N = 40 N"),
            std::string::npos);
  EXPECT_NE(schedule_error("\"amplitude_N\": [6.0, 20.0]", "\"amplitude_N\": [20.0, 6.0]").find("min <= max"),
            std::string::npos);
  EXPECT_NE(schedule_error("\"count\": 8,", "").find("phases[0].count: missing"), std::string::npos);
  EXPECT_NE(schedule_error("\"seed\": 1", "\"seed\": -1").find("seed: -1"), std::string::npos);
  EXPECT_NE(
      schedule_error("\"pull_fraction\": 0.5}", "\"pull_fraction\": 0.5, \"force\": 3}").find("unknown key"),
      std::string::npos);
  EXPECT_NE(schedule_error("\"pull_fraction\": 0.5}", "\"pull_fraction\": 0.5, \"profile\": \"square\"}")
                .find("phases[0].profile: unknown push profile \"square\" (expected rectangular or smooth)"),
            std::string::npos);
  EXPECT_NE(schedule_error("\"pull_fraction\": 0.5}", "\"pull_fraction\": 0.5, \"profile\": 3}")
                .find("phases[0].profile: 3: must be a string"),
            std::string::npos);
}

// A schedule is bounded before anything is drawn: pushes of 1 ms with no gaps over 1e6 s would be
// 1e9 pushes (40 GB); refused, naming the length and the limit.
TEST(PushSchedule, ALengthThatCouldHoldTooManyPushesIsRefused) {
  PushScheduleConfig c;
  PushPhase p;
  p.duration_s = {1e-3, 1e-3};
  p.gap_s = {0.0, 0.0};
  c.phases = {p};
  c.start_s = 0.0;
  c.length_s = 1e6;
  try {
    c.validate();
    ADD_FAILURE() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("more than 4000000 pushes could fit"), std::string::npos)
        << e.what();
  }
  EXPECT_DOUBLE_EQ(c.longest_length_s(), 4000.0);
  c.length_s = 4000.0;
  EXPECT_NO_THROW(c.validate());
  EXPECT_LE(PushSchedule(c).pushes().size(), std::size_t{4'000'000});
}

// A smooth push rises and falls as sin^2 within its duration: zero at both ends, the full
// force at the middle, half the rectangular push's impulse.
TEST(Push, TheSmoothProfileRisesAndFallsWithinTheDuration) {
  const Push smooth{1.0, 0.4, Axis::kX, -12.0, PushProfile::kSmooth};
  EXPECT_EQ(smooth.force_at(0.999), 0.0);
  EXPECT_NEAR(smooth.force_at(1.0), 0.0, 1e-12);
  EXPECT_NEAR(smooth.force_at(1.2), -12.0, 1e-12);
  EXPECT_NEAR(smooth.force_at(1.1), -6.0, 1e-9);
  EXPECT_EQ(smooth.force_at(1.4), 0.0);
  double impulse = 0.0;
  for (int i = 0; i < 400; ++i) impulse += 0.001 * smooth.force_at(1.0 + 0.001 * i);
  EXPECT_NEAR(impulse, -12.0 * 0.4 / 2, 1e-9);
  const Push rectangular{1.0, 0.4, Axis::kX, -12.0};
  EXPECT_EQ(rectangular.force_at(1.0), -12.0);
  EXPECT_EQ(rectangular.force_at(1.3999), -12.0);
  // A schedule's pushes take their phase's profile, and the draws do not change with it.
  PushScheduleConfig c = load_push_schedule(kLearning);
  const PushSchedule rect(c);
  for (auto& p : c.phases) p.profile = PushProfile::kSmooth;
  const PushSchedule smoothed(c);
  ASSERT_EQ(rect.pushes().size(), smoothed.pushes().size());
  for (std::size_t i = 0; i < rect.pushes().size(); ++i) {
    EXPECT_EQ(rect.pushes()[i].start_s, smoothed.pushes()[i].start_s);
    EXPECT_EQ(smoothed.pushes()[i].profile, PushProfile::kSmooth);
  }
}

}  // namespace
}  // namespace robian
