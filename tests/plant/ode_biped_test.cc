// The biped (plant/ode_biped.h) against physics: standing still its CoP is its projected centre
// of mass; with the pelvis held, its sensor is the bolted torso's (eq. 18); pushed slowly it
// tips at the quasi-static threshold; in flight its energy follows the integrator's known bound,
// and its contacts never make energy. Then falls, standing up, the support polygon's geometry,
// and the biped file's refusals.
#include "plant/ode_biped.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "base/file_error.h"
#include "plant/biped_config.h"
#include "plant/ode_torso.h"

namespace robian {
namespace {

const std::string kBipedFile = std::string(ROBIAN_RESOURCES) + "/plant/robian-biped.json";

PlantConfig quiet_biped() {
  PlantConfig c = load_plant_config(kBipedFile);
  c.torso.sensor.force_noise_N = 0.0;
  c.torso.sensor.moment_noise_Nm = 0.0;
  return c;
}

// The polygon's length along x (coordinate 0) or z (1).
double extent(const SupportPolygon& p, int coordinate) {
  double lo = INFINITY, hi = -INFINITY;
  for (int i = 0; i < p.size; ++i) {
    lo = std::min(lo, p.vertex[i][coordinate]);
    hi = std::max(hi, p.vertex[i][coordinate]);
  }
  return hi - lo;
}

void stand(OdeBiped& robot, double seconds, const std::array<double, 3>& push = {}) {
  robot.set_external_force({ExternalForce::Body::kTrunk, push});
  for (long k = 0; k < std::lround(seconds / robot.period()); ++k) robot.advance(Command{});
}

TEST(OdeBiped, TheShippedFileIsROBIANsWeightAndHeight) {
  const PlantConfig c = load_plant_config(kBipedFile);
  ASSERT_TRUE(c.legs);
  EXPECT_EQ(c.kind(), "biped");
  EXPECT_NEAR(c.torso.total_mass(), 13.0, 1e-12);                         // Table I's trunk
  EXPECT_NEAR(c.torso.total_mass() + c.legs->lower_mass(), 30.0, 1e-12);  // §4: 30 kg
  // §4: 1.50 m; the trunk's top is the fall shape's, 0.55 m above O0.
  EXPECT_NEAR(c.legs->sensor_height() + 0.55, 1.50, 1e-9);
  EXPECT_EQ(load_plant_config(std::string(ROBIAN_RESOURCES) + "/plant/robian-torso.json").kind(), "torso");
}

TEST(OdeBiped, StandingStillItsCopIsItsProjectedCentreOfMass) {
  const PlantConfig c = quiet_biped();
  OdeBiped robot(c.torso, *c.legs);
  stand(robot, 2.0);
  const Balance b = *robot.balance();
  EXPECT_FALSE(b.fallen);
  const double weight = robot.total_mass() * c.torso.gravity;
  EXPECT_NEAR(b.feet[0].normal_N + b.feet[1].normal_N, weight, 1e-3 * weight);
  for (const FootState& f : b.feet) {
    EXPECT_TRUE(f.bearing);
    EXPECT_FALSE(f.sliding);
  }
  const std::array<double, 3> com = robot.centre_of_mass();
  EXPECT_NEAR(b.cop[0], com[0], 1e-3);
  EXPECT_NEAR(b.cop[1], com[2], 1e-3);
  // Both soles: the polygon is their hull, 0.22 m long and 0.32 m wide; the CoP at its centre is
  // half a foot length from the front and back edges.
  EXPECT_NEAR(extent(b.support, 0), 0.22, 1e-3);
  EXPECT_NEAR(extent(b.support, 1), 0.32, 1e-3);
  EXPECT_NEAR(b.margin_m, 0.11, 1e-3);
  // The sensor carries the trunk (eq. 18 at rest), the tilt is none.
  EXPECT_NEAR(robot.measure().wrench.force[1], c.torso.total_mass() * c.torso.gravity, 0.05);
  EXPECT_LT(b.tilt_rad, 1e-4);
}

TEST(OdeBiped, WithThePelvisHeldTheSensorIsTheBoltedTorsos) {
  PlantConfig c = quiet_biped();
  c.legs->pelvis_fixed = true;
  OdeBiped robot(c.torso, *c.legs);
  OdeTorso torso(c.torso);
  double worst_force = 0.0, worst_moment = 0.0, largest = 0.0;
  for (int k = 0; k < 3000; ++k) {
    const double t = 0.001 * k;
    Command command;
    command.target = {0.05 * std::sin(6 * t), 0.02 * std::sin(4 * t), 0.05 * std::cos(5 * t)};
    const ExternalForce push{ExternalForce::Body::kTrunk, {15 * std::sin(3 * t), 5.0, -10 * std::cos(2 * t)}};
    robot.set_external_force(push);
    torso.set_external_force(push);
    robot.advance(command);
    torso.advance(command);
    for (int a = 0; a < 3; ++a) {
      worst_force =
          std::max(worst_force, std::abs(robot.measure().wrench.force[a] - torso.measure().wrench.force[a]));
      worst_moment = std::max(worst_moment,
                              std::abs(robot.measure().wrench.moment[a] - torso.measure().wrench.moment[a]));
      if (a != 1) largest = std::max(largest, std::abs(torso.measure().wrench.force[a]));
    }
  }
  EXPECT_GT(largest, 10.0);  // the masses and the push moved the sensor
  // Measured: 5 mN and 0.4 mN m (the solver's softness differs: CFM 1e-9 against 1e-10).
  EXPECT_LT(worst_force, 0.02);
  EXPECT_LT(worst_moment, 0.002);
}

// A push on the trunk that rises over 2 s and holds 2 s, `fraction` of the quasi-static
// threshold m g d / h along `axis` (X: d is half a foot's length; Z: from the centre to a sole's
// outer edge): whether the robot fell.
bool falls_under(Axis axis, double fraction) {
  const PlantConfig c = quiet_biped();
  OdeBiped robot(c.torso, *c.legs);
  const LegsConfig& l = *c.legs;
  const double d = axis == Axis::kX ? 0.5 * l.foot_length_m : 0.5 * (l.hip_width_m + l.foot_width_m);
  const double height = l.sensor_height() + c.torso.push_point[1];
  const double threshold = robot.total_mass() * c.torso.gravity * d / height;
  for (int k = 0; k < 5000 && !robot.balance()->fallen; ++k) {
    const double t = 0.001 * k;
    std::array<double, 3> f{};
    f[static_cast<int>(axis)] = fraction * threshold * std::min(1.0, t / 2.0);
    robot.set_external_force({ExternalForce::Body::kTrunk, f});
    robot.advance(Command{});
  }
  return robot.balance()->fallen;
}

TEST(OdeBiped, ASlowPushTipsItWithinTenPercentOfTheQuasiStaticThreshold) {
  // Measured: it stands at 0.95 of the threshold and falls at 1.00, on both axes.
  EXPECT_FALSE(falls_under(Axis::kX, 0.9));
  EXPECT_TRUE(falls_under(Axis::kX, 1.1));
  EXPECT_FALSE(falls_under(Axis::kZ, 0.9));
  EXPECT_TRUE(falls_under(Axis::kZ, 1.1));
}

TEST(OdeBiped, InFlightItsEnergyFollowsTheIntegratorAndContactsMakeNone) {
  PlantConfig c = quiet_biped();
  c.legs->friction = 0.0;
  c.legs->servos_on = false;
  OdeBiped robot(c.torso, *c.legs);
  robot.raise(0.1);
  const double e0 = robot.energy(), h = robot.period(), g = c.torso.gravity;
  // Free fall under ODE's semi-implicit Euler: each step loses exactly m g^2 h^2 / 2 (the
  // position moves with the new velocity), whatever the joints do, since they do no work.
  int k = 0;
  for (; k < 120; ++k) robot.advance(Command{});
  ASSERT_EQ(robot.contacts(), 0) << "still in flight";
  const double expected = e0 - k * robot.total_mass() * g * g * h * h / 2.0;
  // The rest is the work of the trunk's Y board, which holds its mass's weight in flight too
  // (measured: 0.9 mJ of 260 J).
  EXPECT_NEAR(robot.energy(), expected, 1e-5 * e0);
  // The landing and what follows: the soft contacts dissipate, never create.
  double highest = robot.energy();
  for (; k < 1500; ++k) {
    robot.advance(Command{});
    highest = std::max(highest, robot.energy());
  }
  EXPECT_LE(highest, expected + 1e-4 * e0);
  EXPECT_LT(robot.energy(), expected);
}

TEST(OdeBiped, AFallIsCountedAndStandingUpUndoesIt) {
  PlantConfig c = quiet_biped();
  c.legs->stand_up_after_s = 1e3;  // stood up by hand here
  OdeBiped robot(c.torso, *c.legs);
  stand(robot, 3.0, {60.0, 0.0, 0.0});  // twice the threshold: it falls forward
  Balance b = *robot.balance();
  ASSERT_TRUE(b.fallen);
  EXPECT_EQ(b.falls, 1u);
  EXPECT_GT(b.tilt_rad, 0.5);
  const double t = robot.measure().time;
  ASSERT_TRUE(robot.stand_up());
  b = *robot.balance();
  EXPECT_FALSE(b.fallen);
  EXPECT_EQ(b.falls, 1u);                     // counted once, kept
  EXPECT_DOUBLE_EQ(robot.measure().time, t);  // its clock goes on
  stand(robot, 1.0);
  EXPECT_FALSE(robot.balance()->fallen);
  EXPECT_NEAR(robot.measure().time, t + 1.0, 1e-9);
  robot.reset();
  EXPECT_EQ(robot.balance()->falls, 0u);
  EXPECT_EQ(robot.measure().time, 0.0);
}

TEST(OdeBiped, AfterAFallItStandsUpByItselfAndCarriesOn) {
  const PlantConfig c = quiet_biped();  // stands up 1 s after a fall
  OdeBiped robot(c.torso, *c.legs);
  double fell_at = -1.0, stood_at = -1.0;
  for (int k = 0; k < 6000; ++k) {
    robot.set_external_force({ExternalForce::Body::kTrunk, {k < 1000 ? 60.0 : 0.0, 0.0, 0.0}});
    robot.advance(Command{});
    const Measurement m = robot.measure();
    ASSERT_TRUE(m.stance.known);
    if (m.stance.fallen && fell_at < 0) fell_at = m.time;
    if (fell_at >= 0 && !m.stance.fallen && stood_at < 0) stood_at = m.time;
  }
  ASSERT_GT(fell_at, 0.0);
  EXPECT_NEAR(stood_at - fell_at, c.legs->stand_up_after_s, 2e-3);
  const Measurement m = robot.measure();
  EXPECT_EQ(m.stance.falls, 1u);
  EXPECT_FALSE(m.stance.fallen);
  EXPECT_EQ(m.stance.bearing, 3);  // on both feet again
  EXPECT_GT(m.stance.margin_m, 0.1);
  EXPECT_NEAR(m.time, 6.0, 1e-9);
}

// The push at trunk height (the push point) that tips the robot sideways, quasi-statically: m g
// (from the centre to a sole's outer edge) / (its height).
double lateral_threshold(const OdeBiped& robot, const PlantConfig& c) {
  const LegsConfig& l = *c.legs;
  const double h = l.sensor_height() + c.torso.push_point[1];
  return robot.total_mass() * c.torso.gravity * 0.5 * (l.hip_width_m + l.foot_width_m) / h;
}

// A push towards +Z rising over 2 s to `push`, then held, for `steps` steps in all.
void lean(OdeBiped& robot, double push, int steps) {
  for (int k = 0; k < steps; ++k) {
    robot.set_external_force({ExternalForce::Body::kTrunk, {0.0, 0.0, push * std::min(1.0, k / 2000.0)}});
    robot.advance(Command{});
  }
}

TEST(OdeBiped, ALateralPushNearTheThresholdLiftsTheFarFoot) {
  const PlantConfig c = quiet_biped();
  OdeBiped robot(c.torso, *c.legs);
  const LegsConfig& l = *c.legs;
  const double h = l.sensor_height() + c.torso.push_point[1];
  const double threshold = lateral_threshold(robot, c);
  lean(robot, 0.9 * threshold, 3000);
  const Balance b = *robot.balance();
  EXPECT_FALSE(b.fallen);
  // Pushed towards +Z: the left foot (+Z) bears it all, the right lifts; the polygon is the left
  // sole, and the CoP where the push's moment puts it: m g (CoP - CoM) = F h, the CoM a few mm
  // out with the soles' compression (measured: within 2 mm of it).
  EXPECT_FALSE(b.feet[0].bearing);
  EXPECT_TRUE(b.feet[1].bearing);
  EXPECT_NEAR(extent(b.support, 1), l.foot_width_m, 1e-3);
  EXPECT_GT(b.margin_m, 0.0);
  EXPECT_NEAR(b.cop[1], b.com[1] + 0.9 * threshold * h / (robot.total_mass() * c.torso.gravity), 3e-3);
  EXPECT_GT(b.cop[1], 0.5 * l.hip_width_m);
}

// The sensor turns with the robot, and the inclinometer on C0 says how (Measurement::up): leaning
// on one foot under a steady lateral push, up is the trunk's tilt, and the force less the weight
// (force_less_weight) is what the push alone puts on the sensor. F_Y less the weight alone would
// read a share of the trunk's weight on Z as if it were a push.
TEST(OdeBiped, ItsInclinometerTellsTheSensorsTiltAndTheWeightComesOffWholly) {
  const PlantConfig c = quiet_biped();
  OdeBiped robot(c.torso, *c.legs);
  const double push = 0.95 * lateral_threshold(robot, c);
  lean(robot, push, 4000);
  const Balance b = *robot.balance();
  ASSERT_FALSE(b.fallen);
  ASSERT_FALSE(b.feet[0].bearing);  // on the left foot alone
  const Measurement m = robot.measure();
  const std::array<double, 3>& up = m.up;
  EXPECT_NEAR(std::hypot(up[0], up[1], up[2]), 1.0, 1e-12);
  EXPECT_NEAR(std::acos(up[1]), b.tilt_rad, 1e-9);
  const double weight = c.torso.total_mass() * c.torso.gravity;
  const std::array<double, 3> force = force_less_weight(m, weight);
  // The trunk at rest on its mount: the base holds its weight and the push, F0 = W up - R^T P, so
  // the force less the weight is the push turned into the sensor frame (measured: 0.17 N off, the
  // robot still settling).
  EXPECT_NEAR(std::hypot(force[0], force[1], force[2]), push, 0.3);
  EXPECT_NEAR(force[0] * up[0] + force[1] * up[1] + force[2] * up[2], 0.0, 0.05);  // P is horizontal
  // F_Y less the weight alone is off by the tilted weight's share, W sin(tilt) on Z (measured: 0.49
  // N at 0.0038 rad), which the assertion above would see.
  const std::array<double, 3>& f = m.wrench.force;
  EXPECT_GT(std::hypot(f[0], f[1] - weight, f[2]) - push, 0.45);
}

TEST(SupportPolygon, HullAndMargin) {
  const GroundPoint square[] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0.5, 0.5}, {1, 0}};
  const SupportPolygon p = convex_hull(square, 6);
  ASSERT_EQ(p.size, 4);  // the inner point and the repeated corner dropped
  EXPECT_NEAR(margin_inside(p, {0.5, 0.5}), 0.5, 1e-12);
  EXPECT_NEAR(margin_inside(p, {0.9, 0.5}), 0.1, 1e-12);
  EXPECT_NEAR(margin_inside(p, {1.5, 0.5}), -0.5, 1e-12);
  EXPECT_NEAR(margin_inside(p, {2.0, 2.0}), -std::sqrt(2.0), 1e-12);
  const GroundPoint line[] = {{0, 0}, {1, 0}};
  EXPECT_NEAR(margin_inside(convex_hull(line, 2), {0.5, 0.2}), -0.2, 1e-12);  // no inside
  EXPECT_EQ(margin_inside(SupportPolygon{}, {0, 0}), -std::numeric_limits<double>::infinity());
}

class BipedFile : public ::testing::Test {
 protected:
  std::string error_for(const std::string& text) {
    const auto dir = std::filesystem::temp_directory_path() / ("robian-biped-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    std::filesystem::copy_file(std::string(ROBIAN_RESOURCES) + "/plant/robian-torso.json",
                               dir / "robian-torso.json", std::filesystem::copy_options::overwrite_existing);
    const auto path = dir / "biped.json";
    std::ofstream(path) << text;
    std::string what;
    try {
      load_plant_config(path);
      ADD_FAILURE() << "accepted";
    } catch (const FileError& e) {
      what = e.what();
    }
    std::filesystem::remove_all(dir);
    return what;
  }
  std::string with(const std::string& from, const std::string& to) {
    std::ifstream in(kBipedFile);
    std::string s{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    const auto at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
  }
};

TEST_F(BipedFile, RefusesBadValuesNamingTheField) {
  EXPECT_NE(error_for(with("\"shank_m\": 0.40", "\"shank_m\": -0.4")).find("legs.shank_m"),
            std::string::npos);
  EXPECT_NE(error_for(with("\"friction\": 0.8", "\"friction\": -1")).find("contact.friction"),
            std::string::npos);
  EXPECT_NE(error_for(with("\"step\": \"exact\"", "\"step\": \"fast\"")).find("solver.step"),
            std::string::npos);
  EXPECT_NE(error_for(with("\"tilt_deg\": 30.0", "\"tilt_deg\": 95")).find("fall.tilt_deg"),
            std::string::npos);
  EXPECT_NE(error_for(with("\"knee\": 150.0", "\"knee\": 0")).find("knee"), std::string::npos);
  EXPECT_NE(error_for(with("\"foot\": 1.0", "\"foot\": 1.0, \"toe\": 1")).find("toe"), std::string::npos);
  // Consistency across fields: feet wider than the hips would overlap; an ankle under its sole.
  EXPECT_NE(error_for(with("\"width_m\": 0.12", "\"width_m\": 0.25")).find("feet.width_m"),
            std::string::npos);
  EXPECT_NE(error_for(with("\"ankle_height_m\": 0.08", "\"ankle_height_m\": 0.01")).find("ankle_height_m"),
            std::string::npos);
  EXPECT_NE(
      error_for(with("\"ahead_of_ankle_m\": 0.0", "\"ahead_of_ankle_m\": 0.2")).find("ahead_of_ankle_m"),
      std::string::npos);
  // The trunk it names: missing, or a bad one, named as such.
  EXPECT_NE(
      error_for(with("\"trunk\": \"robian-torso.json\"", "\"trunk\": \"nowhere.json\"")).find("nowhere.json"),
      std::string::npos);
  EXPECT_NE(error_for(with("\"format\": \"robian-biped\"", "\"format\": \"robian-bipod\"")).find("format"),
            std::string::npos);
}

}  // namespace
}  // namespace robian
