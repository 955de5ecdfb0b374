#include "plant/ode_biped.h"

#include <ode/ode.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace robian {
namespace {

constexpr int kMaxContacts = 32;  // boxes touch a plane at 4 points at most, capsules at 2
// The trunk's shape for a fall: a capsule from O0 up, around C1 and its masses.
constexpr double kTrunkRadius = 0.12, kTrunkHeight = 0.55;

// Joints of one leg, in LegsConfig's order: hip roll, hip pitch, knee, ankle pitch, ankle roll.
constexpr int kLegJoints = 5;
constexpr double kSettle_s = 0.5;

}  // namespace

struct OdeBiped::Ode {
  dBodyID pelvis = nullptr;
  std::array<dBodyID, 2> thigh{}, shank{}, foot{};
  std::array<dJointID, 2> hip{}, knee{}, ankle{};  // universal (roll, pitch), hinge, universal (pitch, roll)
  dJointID weld = nullptr;                         // the pelvis to the world, for a test rig

  // Geoms (in no space: each is collided with the ground alone) and who owns them.
  dGeomID ground = nullptr;
  struct Shape {
    dGeomID geom = nullptr;
    dBodyID body = nullptr;
    int foot = -1;  // 0, 1 for a foot; -1 for any other body
  };
  std::array<Shape, 8> shapes{};  // two feet, two shanks, two thighs, the pelvis, the trunk
  int shape_count = 0;

  dJointGroupID contacts = nullptr;
  std::array<dContactGeom, kMaxContacts> contact_geom{};
  std::array<int, kMaxContacts> contact_shape{};
  std::array<dJointFeedback, kMaxContacts> contact_feedback{};
  int contact_count = 0;

  ~Ode() {
    if (contacts) dJointGroupDestroy(contacts);
    for (int i = 0; i < shape_count; ++i) dGeomDestroy(shapes[i].geom);
    if (ground) dGeomDestroy(ground);
  }
};

OdeBiped::OdeBiped(const TorsoConfig& torso, const LegsConfig& legs) : legs_(legs), trunk_(torso) {
  legs_.validate();
  reset();
}

OdeBiped::~OdeBiped() {
  ode_.reset();  // geoms and contact joints before the world
}

void OdeBiped::reset() {
  falls_ = 0;
  build(0.0);
}

bool OdeBiped::stand_up() {
  build(trunk_.measurement().time);
  return true;
}

Measurement OdeBiped::measure() {
  Measurement m = trunk_.measurement();
  const Balance& b = balance_;
  Stance& s = m.stance;
  s.known = true;
  s.fallen = b.fallen;
  for (int f = 0; f < 2; ++f) {
    s.bearing |= static_cast<std::uint8_t>(b.feet[f].bearing << f);
    s.sliding |= static_cast<std::uint8_t>(b.feet[f].sliding << f);
  }
  s.falls = static_cast<std::uint32_t>(b.falls);
  s.cop = b.cop;
  s.margin_m = b.margin_m;
  return m;
}

void OdeBiped::build(double time) {
  const LegsConfig& l = legs_;
  const TorsoConfig& t = trunk_.config();
  ode_.reset();
  world_ = std::make_unique<OdeWorld>();
  ode_ = std::make_unique<Ode>();
  Ode& o = *ode_;
  dWorldID w = world_->id();
  dWorldSetGravity(w, 0.0, -t.gravity, 0.0);
  dWorldSetCFM(w, 1e-9);  // rigid joints, as the torso's: the sensor mount must not sag
  dWorldSetERP(w, 0.2);
  dWorldSetQuickStepNumIterations(w, l.iterations);
  dWorldSetContactSurfaceLayer(w, 0.0);

  auto body = [&](const std::array<double, 3>& at, const dMass& mass) {
    dBodyID b = dBodyCreate(w);
    dBodySetMass(b, &mass);
    dBodySetPosition(b, at[0], at[1], at[2]);
    dBodySetAutoDisableFlag(b, 0);
    return b;
  };
  dMatrix3 y_axis;  // a capsule's axis (its geom's Z) along Y
  dRFromAxisAndAngle(y_axis, 1.0, 0.0, 0.0, M_PI / 2);
  auto shape = [&](dGeomID geom, dBodyID b, int foot) {
    dGeomSetBody(geom, b);
    o.shapes[o.shape_count++] = Ode::Shape{geom, b, foot};
    return geom;
  };
  auto capsule = [&](dBodyID b, double radius, double length) {
    dGeomID g = shape(dCreateCapsule(nullptr, radius, std::max(0.0, length - 2.0 * radius)), b, -1);
    dGeomSetOffsetRotation(g, y_axis);
    return g;
  };

  const double hip_y = l.hip_height(), knee_y = l.ankle_height_m + l.shank_m, o0_y = l.sensor_height();
  dMass m;
  const double pelvis_width = l.hip_width_m + 2.0 * l.limb_radius_m, pelvis_depth = 0.15;
  dMassSetBoxTotal(&m, l.pelvis_kg, pelvis_depth, l.pelvis_height_m, pelvis_width);
  o.pelvis = body({0.0, hip_y + 0.5 * l.pelvis_height_m, 0.0}, m);
  shape(dCreateBox(nullptr, pelvis_depth, l.pelvis_height_m, pelvis_width), o.pelvis, -1);

  for (int s = 0; s < 2; ++s) {
    const double z = (s == 0 ? -0.5 : 0.5) * l.hip_width_m;  // right foot at -Z, left at +Z
    dMassSetCapsuleTotal(&m, l.thigh_kg, 2, l.limb_radius_m,
                         std::max(0.0, l.thigh_m - 2.0 * l.limb_radius_m));
    o.thigh[s] = body({0.0, hip_y - 0.5 * l.thigh_m, z}, m);
    dMassSetCapsuleTotal(&m, l.shank_kg, 2, l.limb_radius_m,
                         std::max(0.0, l.shank_m - 2.0 * l.limb_radius_m));
    o.shank[s] = body({0.0, l.ankle_height_m + 0.5 * l.shank_m, z}, m);
    dMassSetBoxTotal(&m, l.foot_kg, l.foot_length_m, l.foot_height_m, l.foot_width_m);
    o.foot[s] = body({l.foot_ahead_m, 0.5 * l.foot_height_m, z}, m);

    o.hip[s] = dJointCreateUniversal(w, nullptr);
    dJointAttach(o.hip[s], o.pelvis, o.thigh[s]);
    dJointSetUniversalAnchor(o.hip[s], 0.0, hip_y, z);
    dJointSetUniversalAxis1(o.hip[s], 1.0, 0.0, 0.0);  // roll
    dJointSetUniversalAxis2(o.hip[s], 0.0, 0.0, 1.0);  // pitch
    o.knee[s] = dJointCreateHinge(w, nullptr);
    dJointAttach(o.knee[s], o.thigh[s], o.shank[s]);
    dJointSetHingeAnchor(o.knee[s], 0.0, knee_y, z);
    dJointSetHingeAxis(o.knee[s], 0.0, 0.0, 1.0);
    o.ankle[s] = dJointCreateUniversal(w, nullptr);
    dJointAttach(o.ankle[s], o.shank[s], o.foot[s]);
    dJointSetUniversalAnchor(o.ankle[s], 0.0, l.ankle_height_m, z);
    dJointSetUniversalAxis1(o.ankle[s], 0.0, 0.0, 1.0);  // pitch
    dJointSetUniversalAxis2(o.ankle[s], 1.0, 0.0, 0.0);  // roll
  }
  for (int s = 0; s < 2; ++s)
    shape(dCreateBox(nullptr, l.foot_length_m, l.foot_height_m, l.foot_width_m), o.foot[s], s);
  for (int s = 0; s < 2; ++s) {
    capsule(o.shank[s], l.limb_radius_m, l.shank_m);
    capsule(o.thigh[s], l.limb_radius_m, l.thigh_m);
  }
  if (l.pelvis_fixed) {
    o.weld = dJointCreateFixed(w, nullptr);
    dJointAttach(o.weld, o.pelvis, nullptr);
    dJointSetFixed(o.weld);
  }

  trunk_.build(w, o.pelvis, {0.0, o0_y, 0.0});
  dGeomID trunk_geom = capsule(trunk_.body(1), kTrunkRadius, kTrunkHeight);
  dGeomSetOffsetWorldPosition(trunk_geom, 0.0, o0_y + 0.5 * kTrunkHeight, 0.0);

  o.ground = dCreatePlane(nullptr, 0.0, 1.0, 0.0, 0.0);
  o.contacts = dJointGroupCreate(0);
  contact_count_ = 0;
  fallen_s_ = 0.0;
  balance_ = Balance{};
  balance_.falls = falls_;
  // Placed on the ground, it settles into its soles and joints before its clock runs: its first
  // measurement is a robot standing, not one landing.
  init_ode_for_this_thread();
  for (int k = 0; k < std::lround(kSettle_s / t.step_s); ++k) step(Command{});
  trunk_.restart(time);
  balance_.fallen = false;
  balance_.falls = falls_;
}

std::array<double, 5> OdeBiped::joint_angles(int side) const {
  const Ode& o = *ode_;
  return {dJointGetUniversalAngle1(o.hip[side]), dJointGetUniversalAngle2(o.hip[side]),
          dJointGetHingeAngle(o.knee[side]), dJointGetUniversalAngle1(o.ankle[side]),
          dJointGetUniversalAngle2(o.ankle[side])};
}

// Each joint's servo towards the standing posture (every angle 0): a motor row whose speed is
// the error over the time constant, within the joint's torque.
void OdeBiped::servo() {
  const LegsConfig& l = legs_;
  const Ode& o = *ode_;
  const std::array<double, kLegJoints> torque{l.hip_roll.max_torque_Nm, l.hip_pitch.max_torque_Nm,
                                              l.knee.max_torque_Nm, l.ankle_pitch.max_torque_Nm,
                                              l.ankle_roll.max_torque_Nm};
  auto speed = [&](double angle) {
    return std::clamp(-angle / l.servo_time_constant_s, -l.servo_max_speed_rad_s, l.servo_max_speed_rad_s);
  };
  const double on = l.servos_on ? 1.0 : 0.0;
  for (int s = 0; s < 2; ++s) {
    const std::array<double, kLegJoints> q = joint_angles(s);
    dJointSetUniversalParam(o.hip[s], dParamVel, speed(q[0]));
    dJointSetUniversalParam(o.hip[s], dParamFMax, on * torque[0]);
    dJointSetUniversalParam(o.hip[s], dParamVel2, speed(q[1]));
    dJointSetUniversalParam(o.hip[s], dParamFMax2, on * torque[1]);
    dJointSetHingeParam(o.knee[s], dParamVel, speed(q[2]));
    dJointSetHingeParam(o.knee[s], dParamFMax, on * torque[2]);
    dJointSetUniversalParam(o.ankle[s], dParamVel, speed(q[3]));
    dJointSetUniversalParam(o.ankle[s], dParamFMax, on * torque[3]);
    dJointSetUniversalParam(o.ankle[s], dParamVel2, speed(q[4]));
    dJointSetUniversalParam(o.ankle[s], dParamFMax2, on * torque[4]);
  }
}

// This step's contacts with the ground, each a contact joint whose force is read back.
void OdeBiped::collide() {
  const LegsConfig& l = legs_;
  Ode& o = *ode_;
  dJointGroupEmpty(o.contacts);
  o.contact_count = 0;
  const double h = trunk_.config().step_s;
  const double k = l.contact_stiffness_N_per_m, c = l.contact_damping_Ns_per_m;
  dSurfaceParameters surface{};
  surface.mode = dContactSoftERP | dContactSoftCFM | dContactApprox1;
  surface.mu = l.friction;
  surface.soft_erp = h * k / (h * k + c);  // a spring k and damper c per contact point
  surface.soft_cfm = 1.0 / (h * k + c);
  for (int i = 0; i < o.shape_count && o.contact_count < kMaxContacts; ++i) {
    const int room = std::min(4, kMaxContacts - o.contact_count);
    const int n =
        dCollide(o.shapes[i].geom, o.ground, room, &o.contact_geom[o.contact_count], sizeof(dContactGeom));
    for (int j = 0; j < n; ++j) {
      const int at = o.contact_count++;
      dContact contact{};
      contact.surface = surface;
      contact.geom = o.contact_geom[at];
      dJointID joint = dJointCreateContact(world_->id(), o.contacts, &contact);
      dJointAttach(joint, o.shapes[i].body, nullptr);
      dJointSetFeedback(joint, &o.contact_feedback[at]);
      o.contact_shape[at] = i;
    }
  }
}

void OdeBiped::step(const Command& command) {
  const std::uint32_t status = trunk_.before_step(command);
  servo();
  collide();
  if (legs_.stepper == LegsConfig::Stepper::kExact)
    dWorldStep(world_->id(), trunk_.config().step_s);
  else
    dWorldQuickStep(world_->id(), trunk_.config().step_s);
  trunk_.after_step(status);
  measure_balance();
}

void OdeBiped::advance(const Command& command) {
  init_ode_for_this_thread();
  step(command);
  fallen_s_ = balance_.fallen ? fallen_s_ + trunk_.config().step_s : 0.0;
  if (balance_.fallen && fallen_s_ >= legs_.stand_up_after_s - 1e-9) stand_up();
}

void OdeBiped::measure_balance() {
  const LegsConfig& l = legs_;
  const Ode& o = *ode_;
  Balance& b = balance_;
  const bool was_fallen = b.fallen;
  std::array<double, 2> moment_x{}, moment_z{};
  bool other_on_ground = false;
  for (int s = 0; s < 2; ++s) b.feet[s].normal_N = 0.0;
  for (int i = 0; i < o.contact_count; ++i) {
    const int foot = o.shapes[o.contact_shape[i]].foot;
    if (foot < 0) {
      other_on_ground = true;
      continue;
    }
    const double fy = o.contact_feedback[i].f1[1];  // the ground's force on the foot
    b.feet[foot].normal_N += fy;
    moment_x[foot] += fy * o.contact_geom[i].pos[0];
    moment_z[foot] += fy * o.contact_geom[i].pos[2];
  }
  contact_count_ = o.contact_count;
  std::array<GroundPoint, SupportPolygon::kMax> corners{};
  int n = 0;
  double normal = 0.0, mx = 0.0, mz = 0.0;
  for (int s = 0; s < 2; ++s) {
    FootState& f = b.feet[s];
    const double nan = std::numeric_limits<double>::quiet_NaN();
    f.cop = f.normal_N > 0 ? GroundPoint{moment_x[s] / f.normal_N, moment_z[s] / f.normal_N}
                           : GroundPoint{nan, nan};
    f.bearing = f.normal_N > l.contact_threshold_N;
    dVector3 v;
    dBodyGetRelPointVel(o.foot[s], 0.0, -0.5 * l.foot_height_m, 0.0, v);
    f.sliding = f.bearing && std::hypot(v[0], v[2]) > l.slide_speed_mps;
    if (f.bearing) {
      for (const double dx : {-0.5, 0.5})
        for (const double dz : {-0.5, 0.5}) {
          dVector3 p;
          dBodyGetRelPointPos(o.foot[s], dx * l.foot_length_m, -0.5 * l.foot_height_m, dz * l.foot_width_m,
                              p);
          corners[n++] = {p[0], p[2]};
        }
    }
    normal += f.normal_N;
    mx += moment_x[s];
    mz += moment_z[s];
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  b.cop = normal > 0 ? GroundPoint{mx / normal, mz / normal} : GroundPoint{nan, nan};
  b.support = convex_hull(corners.data(), n);
  b.margin_m = normal > 0 ? margin_inside(b.support, b.cop) : -std::numeric_limits<double>::infinity();
  const std::array<double, 3> com = centre_of_mass();
  b.com = {com[0], com[2]};
  const dReal* r = dBodyGetRotation(trunk_.body(1));
  b.tilt_rad = std::acos(std::clamp(static_cast<double>(r[5]), -1.0, 1.0));  // C1's Y axis from the vertical
  if (!was_fallen && (other_on_ground || b.tilt_rad > l.fall_tilt_deg * M_PI / 180.0)) {
    b.fallen = true;
    ++falls_;
  }
  b.falls = falls_;
}

template <typename F>
void OdeBiped::for_each_body(F&& f) const {
  const Ode& o = *ode_;
  for (dBodyID b : {o.pelvis, o.thigh[0], o.thigh[1], o.shank[0], o.shank[1], o.foot[0], o.foot[1]}) f(b);
  for (int i = 0; i < R3pTrunk::kBodies; ++i) f(trunk_.body(i));
}

void OdeBiped::raise(double height_m) {
  for_each_body([&](dBodyID b) {
    const dReal* p = dBodyGetPosition(b);
    dBodySetPosition(b, p[0], p[1] + height_m, p[2]);
  });
  measure_balance();
}

double OdeBiped::total_mass() const { return legs_.lower_mass() + trunk_.config().total_mass(); }

std::array<double, 3> OdeBiped::centre_of_mass() const {
  std::array<double, 3> sum{};
  double mass = 0.0;
  for_each_body([&](dBodyID b) {
    dMass m;
    dBodyGetMass(b, &m);
    const dReal* p = dBodyGetPosition(b);
    for (int a = 0; a < 3; ++a) sum[a] += m.mass * p[a];
    mass += m.mass;
  });
  for (double& s : sum) s /= mass;
  return sum;
}

double OdeBiped::energy() const {
  const double g = trunk_.config().gravity;
  double e = 0.0;
  for_each_body([&](dBodyID b) {
    dMass m;
    dBodyGetMass(b, &m);
    const dReal* p = dBodyGetPosition(b);
    const dReal* v = dBodyGetLinearVel(b);
    const dReal* w = dBodyGetAngularVel(b);
    dVector3 wb;  // the angular velocity in the body's frame, where its inertia is
    dBodyVectorFromWorld(b, w[0], w[1], w[2], wb);
    double rotational = 0.0;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) rotational += wb[i] * m.I[4 * i + j] * wb[j];
    e += 0.5 * m.mass * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) + 0.5 * rotational + m.mass * g * p[1];
  });
  return e;
}

}  // namespace robian
