#include "plant/ode_torso.h"
#include "plant/linear_loop.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <vector>

#include "base/format.h"
#include "engine/network_file.h"

namespace robian {
namespace {

TorsoConfig quiet_config() {
  TorsoConfig c;  // Table I values and our actuator choices, without sensor noise
  c.sensor.force_noise_N = 0.0;
  c.sensor.moment_noise_Nm = 0.0;
  return c;
}

using V3 = std::array<double, 3>;
V3 cross(const V3& a, const V3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

TEST(OdeTorso, AtRestTheSensorCarriesTheTrunksWeight) {
  OdeTorso torso(quiet_config());
  for (int i = 0; i < 500; ++i) torso.advance(Command{});
  const Wrench w = torso.exact_wrench();
  const double weight = 13.0 * 9.81;  // Table I: 0.5 + 5 + 2 + 3 + 2.5 kg
  EXPECT_NEAR(w.force[1], weight, 1e-6 * weight);
  for (int a : {0, 2}) EXPECT_NEAR(w.force[a], 0.0, 1e-6);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(w.moment[a], 0.0, 1e-6);
  EXPECT_NEAR(torso.measure().time, 0.5, 1e-12);
}

// Bolted down, the sensor never turns: its vertical is Y, and the force less the weight is F_Y - W
// and the other axes as measured, to the bit (the experiment's figures on the torso rest on it).
TEST(OdeTorso, ItsSensorNeverTurnsAndOnlyFYHasTheWeightTakenOff) {
  OdeTorso torso(quiet_config());
  torso.set_external_force({ExternalForce::Body::kTrunk, {12.0, -3.0, 7.0}});
  for (int i = 0; i < 300; ++i) {
    torso.advance(Command{{0.03 * std::sin(0.02 * i), 0.01, -0.02}});
    const Measurement m = torso.measure();
    ASSERT_EQ(m.up, (std::array<double, 3>{0.0, 1.0, 0.0})) << "step " << i;
    const std::array<double, 3> f = force_less_weight(m, 127.53);
    ASSERT_EQ(f, (std::array<double, 3>{m.wrench.force[0], m.wrench.force[1] - 127.53, m.wrench.force[2]}));
  }
}

TEST(OdeTorso, SensorWrenchFollowsEquation18) {
  // Moving masses plus external forces F1 (on C1, at the push point) and F2 (on C0).
  OdeTorso torso(quiet_config());
  const TorsoConfig& c = torso.config();
  const V3 g{0.0, -c.gravity, 0.0};
  double worst_force = 0.0, worst_moment = 0.0;
  for (int k = 0; k < 2000; ++k) {
    const double t = k * c.step_s;
    Command cmd;
    cmd.target = {0.05 * std::sin(9.0 * t), 0.03 * std::sin(5.0 * t + 1.0), -0.05 * std::sin(7.0 * t + 2.0)};
    torso.set_external_force(
        {ExternalForce::Body::kTrunk, {15.0 * std::sin(3.0 * t), -4.0, 10.0 * std::cos(2.0 * t)}});
    torso.set_external_force({ExternalForce::Body::kBase, {2.0, 3.0 * std::sin(t), -1.5}});
    torso.advance(cmd);

    // eq. 18: F0 = sum m_i (gamma_i - g) - F1 - F2,
    //         M0 = sum (h'(i, O0) - M(m_i g, O0)) - M(F1, O0) - M(F2, O0); F2 acts at O0 and
    // nothing rotates (the trunk is locked, the masses slide), so h'(i, O0) = OG_i x m_i gamma_i.
    V3 f{}, m{};
    for (int i = 0; i < 5; ++i) {
      const auto& b0 = torso.before(i);
      const auto& b1 = torso.after(i);
      V3 inertial{};
      for (int a = 0; a < 3; ++a)
        inertial[a] = torso.body_mass(i) * ((b1.velocity[a] - b0.velocity[a]) / c.step_s - g[a]);
      const V3 moment = cross(b0.position, inertial);
      for (int a = 0; a < 3; ++a) {
        f[a] += inertial[a];
        m[a] += moment[a];
      }
    }
    const V3 push_moment = cross(c.push_point, torso.trunk_force());
    for (int a = 0; a < 3; ++a) {
      f[a] -= torso.trunk_force()[a] + torso.base_force()[a];
      m[a] -= push_moment[a];
    }
    const Wrench& w = torso.exact_wrench();
    for (int a = 0; a < 3; ++a) {
      worst_force = std::max(worst_force, std::abs(w.force[a] - f[a]) / std::max(1.0, std::abs(f[a])));
      worst_moment = std::max(worst_moment, std::abs(w.moment[a] - m[a]) / std::max(1.0, std::abs(m[a])));
    }
  }
  EXPECT_LT(worst_force, 1e-6);
  EXPECT_LT(worst_moment, 1e-6);
  RecordProperty("eq18_worst_relative_force_error", std::to_string(worst_force));
  RecordProperty("eq18_worst_relative_moment_error", std::to_string(worst_moment));
}

TEST(OdeTorso, CouplingRatiosOfEquation17) {
  // A steady push on C1 with the masses held: M_Z / F_X and M_X / F_Z are set by the push
  // point's height h above O0 (k2 = -h and k1 = +h in eq. 17's M_X = k1 F_Z, M_Z = k2 F_X).
  OdeTorso torso(quiet_config());
  const double h = torso.config().push_point[1];
  torso.set_external_force({ExternalForce::Body::kTrunk, {20.0, 0.0, 0.0}});
  for (int i = 0; i < 300; ++i) torso.advance(Command{});
  const Wrench wx = torso.exact_wrench();
  torso.set_external_force({ExternalForce::Body::kTrunk, {0.0, 0.0, 20.0}});
  for (int i = 0; i < 300; ++i) torso.advance(Command{});
  const Wrench wz = torso.exact_wrench();
  const double k2 = wx.moment[2] / wx.force[0];
  const double k1 = wz.moment[0] / wz.force[2];
  EXPECT_NEAR(k2, -h, 1e-3);
  EXPECT_NEAR(k1, h, 1e-3);
  RecordProperty("k1_MX_over_FZ", std::to_string(k1));
  RecordProperty("k2_MZ_over_FX", std::to_string(k2));
  std::printf("eq. 17 coupling with masses held: M_X/F_Z = %.4f m, M_Z/F_X = %.4f m\n", k1, k2);
}

TEST(OdeTorso, ActuatorsReachTargetsWithinTheirLimits) {
  OdeTorso torso(quiet_config());
  const TorsoConfig& c = torso.config();
  Command cmd;
  cmd.target = {0.04, -0.02, 1.0};  // Z beyond its stroke: clamped
  double fastest = 0.0;
  for (int i = 0; i < 1000; ++i) {
    torso.advance(cmd);
    fastest = std::max(fastest, std::abs(torso.after(2).velocity[0]));
  }
  const auto p = torso.mass_positions();
  EXPECT_NEAR(p[0], 0.04, 1e-4);
  EXPECT_NEAR(p[1], -0.02, 1e-3);  // the Y motor also carries the mass's weight
  EXPECT_LE(p[2], c.actuator[2].stroke_m + 1e-4);
  EXPECT_GT(p[2], c.actuator[2].stroke_m - 1e-3);
  EXPECT_LE(fastest, c.actuator[0].max_speed_mps * (1.0 + 1e-6)) << fastest - c.actuator[0].max_speed_mps;
  EXPECT_GT(fastest, 0.5 * c.actuator[0].max_speed_mps);  // the speed limit was reached, not just respected
  EXPECT_TRUE(torso.measure().status & kStatusStrokeLimit);
  // Encoders count whole resolution steps.
  for (int a = 0; a < 3; ++a) {
    const double counts = torso.measure().encoder[a] / c.sensor.encoder_resolution_m;
    EXPECT_NEAR(counts, std::round(counts), 1e-6);
    EXPECT_NEAR(torso.measure().encoder[a], p[a], c.sensor.encoder_resolution_m);
  }
}

TEST(OdeTorso, ForceLimitSaturatesAndIsFlagged) {
  TorsoConfig c = quiet_config();
  c.actuator[0].max_force_N = 2.0;  // 2 kg mass: at most 1 m/s^2
  OdeTorso torso(c);
  Command cmd;
  cmd.target = {0.05, 0.0, 0.0};
  torso.advance(cmd);
  const double a = (torso.after(2).velocity[0] - torso.before(2).velocity[0]) / c.step_s;
  EXPECT_NEAR(a, 1.0, 1e-3);
  EXPECT_TRUE(torso.measure().status & kStatusForceSaturated);
}

TEST(OdeTorso, NonFiniteCommandIsRefusedCountedAndHeld) {
  OdeTorso torso(quiet_config());
  Command cmd;
  cmd.target = {0.03, 0.0, 0.0};
  for (int i = 0; i < 500; ++i) torso.advance(cmd);
  const double held = torso.mass_positions()[0];
  cmd.target = {NAN, 0.0, -0.05};
  for (int i = 0; i < 200; ++i) torso.advance(cmd);
  EXPECT_EQ(torso.rejected_commands(), 200u);
  EXPECT_TRUE(torso.measure().status & kStatusCommandRejected);
  EXPECT_NEAR(torso.mass_positions()[0], held, 1e-6);
  EXPECT_NEAR(torso.mass_positions()[2], 0.0, 1e-6);  // the finite Z part was refused too
  cmd.target = {0.0, 0.0, 0.0};
  torso.advance(cmd);
  EXPECT_FALSE(torso.measure().status & kStatusCommandRejected);
}

TEST(OdeTorso, SameSeedSameTrajectoryBitForBit) {
  TorsoConfig c;  // with sensor noise
  c.sensor.force_noise_N = 0.5;
  c.sensor.moment_noise_Nm = 0.05;
  OdeTorso a(c), b(c);
  auto drive = [](OdeTorso& torso, int k) {
    Command cmd;
    cmd.target = {0.05 * std::sin(0.01 * k), 0.0, 0.04 * std::cos(0.013 * k)};
    torso.set_external_force({ExternalForce::Body::kTrunk, {k % 700 < 300 ? 25.0 : 0.0, 0.0, -10.0}});
    torso.advance(cmd);
    return torso.measure();
  };
  auto same = [](const Measurement& x, const Measurement& y) {
    return std::memcmp(&x.wrench, &y.wrench, sizeof(Wrench)) == 0 && x.encoder == y.encoder &&
           x.time == y.time;
  };
  std::vector<Measurement> first;
  for (int k = 0; k < 3000; ++k) {
    const Measurement ma = drive(a, k), mb = drive(b, k);
    ASSERT_TRUE(same(ma, mb)) << "step " << k;
    first.push_back(ma);
  }
  // reset() replays the same trajectory, noise included.
  a.reset();
  EXPECT_EQ(a.measure().time, 0.0);
  for (int k = 0; k < 3000; ++k) ASSERT_TRUE(same(drive(a, k), first[k])) << "after reset, step " << k;
}

TEST(OdeTorso, SensorNoiseAndBiasAsConfigured) {
  TorsoConfig c;
  c.sensor.force_noise_N = 0.5;
  c.sensor.force_bias_N = {1.0, 0.0, -2.0};
  OdeTorso torso(c);
  double sum = 0.0, sq = 0.0, sum_z = 0.0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    torso.advance(Command{});
    const double e = torso.measure().wrench.force[0] - torso.exact_wrench().force[0];
    sum += e;
    sq += e * e;
    sum_z += torso.measure().wrench.force[2] - torso.exact_wrench().force[2];
  }
  const double mean = sum / n, sd = std::sqrt(sq / n - mean * mean);
  EXPECT_NEAR(mean, 1.0, 0.02);
  EXPECT_NEAR(sd, 0.5, 0.02);
  EXPECT_NEAR(sum_z / n, -2.0, 0.02);
}

class TorsoFile : public ::testing::Test {
 protected:
  std::string error_for(const std::string& text) {
    const auto path =
        std::filesystem::temp_directory_path() / ("robian-torso-" + std::to_string(::getpid()) + ".json");
    std::ofstream(path) << text;
    try {
      load_torso_config(path);
    } catch (const FileError& e) {
      std::filesystem::remove(path);
      const std::string what = e.what();
      EXPECT_EQ(what.rfind(path.string(), 0), 0u) << what;
      return what;
    }
    std::filesystem::remove(path);
    ADD_FAILURE() << "accepted";
    return {};
  }
  std::string good() {
    std::ifstream in(std::string(ROBIAN_RESOURCES) + "/plant/robian-torso-small.json");
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  }
  std::string with(const std::string& from, const std::string& to) {
    std::string s = good();
    const auto at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
  }
};

TEST_F(TorsoFile, ShippedFileLoadsWithTableOneValues) {
  const TorsoConfig c = load_torso_config(std::string(ROBIAN_RESOURCES) + "/plant/robian-torso.json");
  EXPECT_EQ(c.m0, 0.5);
  EXPECT_EQ(c.m1, 5.0);
  EXPECT_EQ(c.mass, (std::array<double, 3>{2.0, 3.0, 2.5}));
  EXPECT_EQ(c.inertia_y, 0.28);
  EXPECT_EQ(c.l1, 0.1);
  EXPECT_EQ(c.l2, 0.2);
  EXPECT_TRUE(c.rotation_locked);
  EXPECT_NO_THROW(OdeTorso{c});
}

TEST_F(TorsoFile, BadValuesAreNamed) {
  // The step is the board's measurement period, which the link protocol holds to [1e-4, 1] s.
  EXPECT_NE(error_for(with("\"step_s\": 0.001", "\"step_s\": 1e-300")).find("step_s: 1e-300"),
            std::string::npos);
  {
    TorsoConfig tiny;
    tiny.step_s = 1e-6;
    EXPECT_THROW(tiny.validate(), std::invalid_argument);
  }
  EXPECT_NE(error_for(with("\"x\": 2.0", "\"x\": -2.0")).find("masses_kg.x: -2: must be > 0"),
            std::string::npos);
  EXPECT_NE(error_for(with("\"x\": {\"stroke_m\": 0.08", "\"x\": {\"stroke_m\": 0"))
                .find("actuators.x.stroke_m: 0"),
            std::string::npos);
  EXPECT_NE(error_for(with("\"gravity\": 9.81", "\"gravity\": null")).find("gravity: null: must be a number"),
            std::string::npos);
  EXPECT_NE(error_for(with("\"gravity\": 9.81", "\"gravty\": 9.81")).find("gravty: unknown key"),
            std::string::npos);
  EXPECT_NE(error_for(with("\"inertia_y_kgm2\": 0.28,", "")).find("inertia_y_kgm2: missing"),
            std::string::npos);
  EXPECT_NE(error_for(with("\"version\": 1", "\"version\": 7")).find("version: 7"), std::string::npos);
  // The boards' command path.
  const std::string path = "\"command_path\": {\"mode\": \"hold\", \"period_s\": 0.01}";
  EXPECT_NE(
      error_for(with(path, "\"command_path\": {\"mode\": \"jump\", \"period_s\": 0.01}"))
          .find("command_path.mode: unknown command path \"jump\" (expected hold, interpolate or spline)"),
      std::string::npos);
  EXPECT_NE(error_for(with(path, "\"command_path\": {\"mode\": \"spline\", \"period_s\": 0}"))
                .find("command_path.period_s: 0"),
            std::string::npos);
  EXPECT_NE(error_for(with(path, "\"command_path\": {\"mode\": \"spline\", \"period_s\": 0.0105}"))
                .find("command_path.period_s = 0.0105: must be a whole number of physics steps"),
            std::string::npos);
  EXPECT_NE(
      error_for(with(path, "\"command_path\": {\"period_s\": 0.01}")).find("command_path.mode: missing"),
      std::string::npos);
  EXPECT_NE(error_for(with(path, "\"command_path\": {\"mode\": \"hold\", \"period\": 0.01}"))
                .find("command_path.period: unknown key"),
            std::string::npos);
  EXPECT_NE(error_for(with(path, "\"command_path\": \"spline\"")).find("command_path"), std::string::npos);
  EXPECT_NE(
      error_for(with(path, "\"command_path\": {\"mode\": \"hold\", \"period_s\": 0.01, \"delay_s\": 0.0015}"))
          .find("command_path.delay_s = 0.0015: must be a whole number of physics steps"),
      std::string::npos);
  EXPECT_NE(
      error_for(with(path, "\"command_path\": {\"mode\": \"hold\", \"period_s\": 0.01, \"delay_s\": 0.2}"))
          .find("command_path.delay_s = 0.2"),
      std::string::npos);
  EXPECT_NE(
      error_for(with(path, "\"command_path\": {\"mode\": \"hold\", \"period_s\": 0.01, \"delay_s\": -0.001}"))
          .find("command_path.delay_s"),
      std::string::npos);
  EXPECT_NE(error_for(with(path,
                           "\"command_path\": {\"mode\": \"hold\", \"period_s\": 0.01, "
                           "\"missed_tick\": \"skip\"}"))
                .find("command_path.missed_tick: \"skip\": must be \"hold\" or \"extrapolate\""),
            std::string::npos);
  for (const char* p : {"0.6", "-0.1", "\"often\""})
    EXPECT_NE(error_for(with(path, cat("\"command_path\": {\"mode\": \"hold\", \"period_s\": 0.01, "
                                       "\"late_probability\": ",
                                       p, "}")))
                  .find("command_path.late_probability"),
              std::string::npos)
        << p;
  EXPECT_NE(error_for("{\"format\": ").find("not valid JSON"), std::string::npos);
  EXPECT_NE(error_for(with("\"push_point_m\": [0.0, 0.3, 0.0]", "\"push_point_m\": [0.0, 0.3]"))
                .find("push_point_m"),
            std::string::npos);
}

// A command delay of d physics steps (a link) shifts the boards' response by d steps, in the ODE
// torso and in the linear loop alike (the same ClientBoard), for every command path.
TEST(OdeTorso, ACommandDelayShiftsTheResponseByWholeSteps) {
  for (CommandPath path : {CommandPath::kHold, CommandPath::kInterpolate, CommandPath::kSpline}) {
    TorsoConfig t;
    t.command_path = path;
    t.command_period_s = t.step_s;  // a tick every step: the delay alone shifts the response
    TorsoConfig late = t;
    late.command_delay_s = 3 * t.step_s;
    OdeTorso now_torso(t), late_torso(late);
    LinearAxisLoop now_loop(t, 0), late_loop(late, 0);
    std::vector<double> ode_now, ode_late, lin_now, lin_late;
    Command c;
    for (int k = 0; k < 40; ++k) {
      c.target = {k < 20 ? 0.01 : -0.005, 0.0, 0.0};
      now_torso.advance(c), late_torso.advance(c);
      ode_now.push_back(now_torso.measure().encoder[0]), ode_late.push_back(late_torso.measure().encoder[0]);
      lin_now.push_back(now_loop.step(c.target[0])), lin_late.push_back(late_loop.step(c.target[0]));
    }
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(ode_late[k], 0.0);
      EXPECT_EQ(lin_late[k], 0.0);
    }
    for (int k = 3; k < 40; ++k) {
      EXPECT_NEAR(ode_late[k], ode_now[k - 3], 1e-5) << "step " << k;  // the encoders' resolution
      EXPECT_DOUBLE_EQ(lin_late[k], lin_now[k - 3]) << "step " << k;
    }
  }
}

// command_late_probability: a late target misses the board's tick, and the board goes on with the
// one it applied before for that command period; the next on-time target replaces it. The same
// torso on time, handed what the late one should have applied, measures the same bit for bit.
TEST(OdeTorso, ALateTargetMissesOneTickAndTheNewestThenWins) {
  for (CommandPath path : {CommandPath::kHold, CommandPath::kInterpolate}) {
    TorsoConfig on_time;
    on_time.command_path = path;
    TorsoConfig late = on_time;
    late.command_late_probability = 0.5;
    OdeTorso a(late), b(on_time);
    const int steps = on_time.steps_per_command();
    Command sent, applied;  // what a is sent, what b is given
    int late_periods = 0;
    for (int period = 0; period < 80; ++period) {
      sent.target = {0.02 * std::sin(0.7 * period), 0.01 * std::cos(0.3 * period), -0.001 * period};
      const std::uint64_t before = a.late_commands();
      a.advance(sent);
      const bool missed = a.late_commands() == before + 1;
      late_periods += missed;
      if (!missed) applied = sent;
      b.advance(applied);
      for (int s = 1; s < steps; ++s) a.advance(sent), b.advance(applied);
      ASSERT_EQ(a.measure().encoder, b.measure().encoder) << "period " << period;
      ASSERT_EQ(a.measure().wrench.force, b.measure().wrench.force) << "period " << period;
    }
    EXPECT_GT(late_periods, 20);  // 40 expected of 80
    EXPECT_LT(late_periods, 60);
    a.reset();
    EXPECT_EQ(a.late_commands(), 0u);
  }
}

TEST(OdeTorso, RejectsUnphysicalConfig) {
  TorsoConfig c;
  c.inertia_y = 0.001;  // less than the masses' own inertia
  EXPECT_THROW(OdeTorso{c}, std::invalid_argument);
  c = TorsoConfig{};
  c.mass[1] = 0.0;
  EXPECT_THROW(OdeTorso{c}, std::invalid_argument);
}

}  // namespace
}  // namespace robian
