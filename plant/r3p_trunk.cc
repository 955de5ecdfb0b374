#include "plant/r3p_trunk.h"

#include <ode/ode.h>
#include <ode/threading_impl.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <stdexcept>

#include "base/format.h"

namespace robian {
namespace {

static_assert(std::is_same_v<dReal, double>, "the plant models need ODE built in double precision");

constexpr double kMassRadius = 0.03;  // the sliding masses as small spheres (m)
constexpr double kBaseRadius = 0.05;  // C0 as a sphere centred on O0 (m)

double sphere_inertia(double mass, double radius) { return 0.4 * mass * radius * radius; }

}  // namespace

void init_ode_for_this_thread() {
  static std::once_flag once;
  std::call_once(once, [] { dInitODE2(0); });
  thread_local bool thread_ready = false;
  if (!thread_ready) thread_ready = dAllocateODEDataForThread(dAllocateMaskAll) != 0;
}

OdeWorld::OdeWorld() {
  init_ode_for_this_thread();
  world_ = dWorldCreate();
  threading_ = dThreadingAllocateSelfThreadedImplementation();
  dWorldSetStepThreadingImplementation(world_, dThreadingImplementationGetFunctions(threading_), threading_);
}

OdeWorld::~OdeWorld() {
  dWorldSetStepThreadingImplementation(world_, nullptr, nullptr);
  dWorldDestroy(world_);  // its bodies and joints too
  dThreadingFreeImplementation(threading_);
}

struct R3pTrunk::Ode {
  dBodyID base = nullptr;  // what C0 is welded to; nullptr: the world
  std::array<dBodyID, kBodies> body{};
  dJointID mount = nullptr;  // C0 to the base: the 6-axis sensor
  dJointID trunk = nullptr;  // C1 to C0 about Y0 (fixed when locked)
  std::array<dJointID, 3> slider{};
  dJointFeedback mount_feedback{};
};

R3pTrunk::R3pTrunk(const TorsoConfig& config) : config_(config), ode_(std::make_unique<Ode>()) {
  config_.validate();
  const double masses_own =
      sphere_inertia(config_.m0, kBaseRadius) + sphere_inertia(config_.mass[0], kMassRadius) +
      sphere_inertia(config_.mass[1], kMassRadius) + sphere_inertia(config_.mass[2], kMassRadius);
  if (!(config_.inertia_y > masses_own))
    throw std::invalid_argument(cat("inertia_y = ", config_.inertia_y,
                                    " kg m^2 is below what C0 and the masses alone contribute (", masses_own,
                                    ")"));
}

R3pTrunk::~R3pTrunk() = default;

dxBody* R3pTrunk::body(int i) const { return ode_->body[i]; }

double R3pTrunk::body_mass(int i) const {
  return i == 0 ? config_.m0 : i == 1 ? config_.m1 : config_.mass[i - 2];
}

void R3pTrunk::build(dxWorld* world, dxBody* base, const std::array<double, 3>& origin) {
  const TorsoConfig& c = config_;
  Ode& o = *ode_;
  o = Ode{};
  o.base = base;
  auto make_body = [&](int i, const std::array<double, 3>& at, double mass, double own_inertia) {
    dBodyID b = dBodyCreate(world);
    dMass m;
    dMassSetZero(&m);
    dMassSetParameters(&m, mass, 0, 0, 0, own_inertia, own_inertia, own_inertia, 0, 0, 0);
    dBodySetMass(b, &m);
    dBodySetPosition(b, origin[0] + at[0], origin[1] + at[1], origin[2] + at[2]);
    dBodySetAutoDisableFlag(b, 0);
    o.body[i] = b;
  };
  // C1 carries whatever of Iy (Table I: the whole trunk about Y0) the other bodies do not:
  // at neutral every centre lies on Y0, so only their own inertia counts.
  const double own_masses = sphere_inertia(c.mass[0], kMassRadius) + sphere_inertia(c.mass[1], kMassRadius) +
                            sphere_inertia(c.mass[2], kMassRadius);
  const double i_base = sphere_inertia(c.m0, kBaseRadius);
  make_body(0, {0.0, 0.0, 0.0}, c.m0, i_base);
  make_body(1, {0.0, c.l1, 0.0}, c.m1, c.inertia_y - own_masses - i_base);
  for (int a = 0; a < 3; ++a)
    make_body(2 + a, c.mass_neutral[a], c.mass[a], sphere_inertia(c.mass[a], kMassRadius));

  o.mount = dJointCreateFixed(world, nullptr);
  dJointAttach(o.mount, o.body[0], base);
  dJointSetFixed(o.mount);
  dJointSetFeedback(o.mount, &o.mount_feedback);

  if (c.rotation_locked) {
    o.trunk = dJointCreateFixed(world, nullptr);
    dJointAttach(o.trunk, o.body[1], o.body[0]);
    dJointSetFixed(o.trunk);
  } else {
    o.trunk = dJointCreateHinge(world, nullptr);
    dJointAttach(o.trunk, o.body[1], o.body[0]);
    dJointSetHingeAnchor(o.trunk, origin[0], origin[1], origin[2]);
    dJointSetHingeAxis(o.trunk, 0.0, 1.0, 0.0);
  }

  for (int a = 0; a < 3; ++a) {
    dJointID s = dJointCreateSlider(world, nullptr);
    dJointAttach(s, o.body[2 + a], o.body[1]);
    dJointSetSliderAxis(s, a == 0, a == 1, a == 2);
    dJointSetSliderParam(s, dParamLoStop, -c.actuator[a].stroke_m);
    dJointSetSliderParam(s, dParamHiStop, c.actuator[a].stroke_m);
    dJointSetSliderParam(s, dParamFMax, 0.0);  // no ODE motor: the board's loop applies a force
    o.slider[a] = s;
  }
  restart(0.0);
}

void R3pTrunk::restart(double time) {
  measurement_ = Measurement{};
  measurement_.time = time;
  exact_ = Wrench{};
  // At rest the sensor carries the trunk's weight (eq. 18 with no acceleration).
  exact_.force[1] = config_.total_mass() * config_.gravity;
  measurement_.wrench = exact_;
  for (int a = 0; a < 3; ++a) {
    measurement_.wrench.force[a] += config_.sensor.force_bias_N[a];
    measurement_.wrench.moment[a] += config_.sensor.moment_bias_Nm[a];
  }
  held_target_ = {};
  received_ = {};
  late_steps_ = 0;
  late_commands_ = 0;
  late_rng_.seed(config_.sensor.seed ^ 0x6c617465ull);  // "late": apart from the noise's
  for (int a = 0; a < 3; ++a) boards_[a] = ClientBoard(config_, a);
  motor_force_ = {};
  motor_saturated_ = {};
  force_trunk_ = {};
  force_base_ = {};
  rejected_commands_ = 0;
  rng_.seed(config_.sensor.seed);
  has_spare_ = false;
  read_state(before_);
  after_ = before_;
}

void R3pTrunk::set_external_force(const ExternalForce& f) {
  auto& target = f.body == ExternalForce::Body::kTrunk ? force_trunk_ : force_base_;
  for (int a = 0; a < 3; ++a) target[a] = std::isfinite(f.force[a]) ? f.force[a] : 0.0;
}

void R3pTrunk::clear_external_forces() {
  force_trunk_ = {};
  force_base_ = {};
}

std::array<double, 3> R3pTrunk::mass_positions() const {
  std::array<double, 3> p{};
  for (int a = 0; a < 3; ++a) p[a] = dJointGetSliderPosition(ode_->slider[a]);
  return p;
}

std::array<double, 3> R3pTrunk::push_point_world() const {
  const auto& p = config_.push_point;
  if (!ode_->base) return p;  // C0 is the world's origin, unrotated
  dVector3 w;
  dBodyGetRelPointPos(ode_->body[0], p[0], p[1], p[2], w);
  return {w[0], w[1], w[2]};
}

void R3pTrunk::read_state(std::array<BodyState, kBodies>& out) const {
  for (int i = 0; i < kBodies; ++i) {
    const dReal* p = dBodyGetPosition(ode_->body[i]);
    const dReal* v = dBodyGetLinearVel(ode_->body[i]);
    out[i].position = {p[0], p[1], p[2]};
    out[i].velocity = {v[0], v[1], v[2]};
  }
}

double R3pTrunk::gaussian() {
  // Box-Muller on our own uniform draws, so the noise sequence is the same everywhere.
  if (has_spare_) {
    has_spare_ = false;
    return spare_gaussian_;
  }
  const double u1 = (static_cast<double>(rng_() >> 11) + 1.0) * 0x1.0p-53;  // ]0, 1]
  const double u2 = static_cast<double>(rng_() >> 11) * 0x1.0p-53;
  const double r = std::sqrt(-2.0 * std::log(u1));
  spare_gaussian_ = r * std::sin(2.0 * M_PI * u2);
  has_spare_ = true;
  return r * std::cos(2.0 * M_PI * u2);
}

std::uint32_t R3pTrunk::before_step(const Command& command) {
  const TorsoConfig& c = config_;
  Ode& o = *ode_;
  std::uint32_t status = c.rotation_locked ? kStatusOk : kStatusRotationUnlocked;

  // A non-finite command is refused whole: the masses hold the last accepted targets.
  const bool finite =
      std::all_of(command.target.begin(), command.target.end(), [](double x) { return std::isfinite(x); });
  if (finite) {
    std::array<double, 3> target{};
    for (int a = 0; a < 3; ++a)
      target[a] = std::clamp(command.target[a], -c.actuator[a].stroke_m, c.actuator[a].stroke_m);
    if (c.command_late_probability > 0.0 && target != received_ && late_steps_ == 0 &&
        static_cast<double>(late_rng_() >> 11) * 0x1.0p-53 < c.command_late_probability) {
      late_steps_ = c.steps_per_command();  // it misses the tick: one more period of the one before
      ++late_commands_;
      miss_next_tick();
    }
    received_ = target;
  } else {
    ++rejected_commands_;
    status |= kStatusCommandRejected;
  }

  if (late_steps_ > 0)
    --late_steps_;
  else
    held_target_ = received_;  // the newest target: a late one arrives with (or before) the next

  // The client boards: command path and position loop, within the motor's curve.
  for (int a = 0; a < 3; ++a) {
    const ActuatorConfig& act = c.actuator[a];
    const double x = dJointGetSliderPosition(o.slider[a]), v = dJointGetSliderPositionRate(o.slider[a]);
    const double f = boards_[a].force(held_target_[a], x, v);
    motor_force_[a] = act.available_force(f, v);
    motor_saturated_[a] = motor_force_[a] != f;
    dJointAddSliderForce(o.slider[a], motor_force_[a]);
  }

  const auto& f1 = force_trunk_;
  const auto p1 = push_point_world();
  dBodyAddForceAtPos(o.body[1], f1[0], f1[1], f1[2], p1[0], p1[1], p1[2]);
  dBodyAddForce(o.body[0], force_base_[0], force_base_[1], force_base_[2]);

  read_state(before_);
  return status;
}

void R3pTrunk::after_step(std::uint32_t status) {
  const TorsoConfig& c = config_;
  Ode& o = *ode_;
  read_state(after_);

  // The sensor: what the base exerts on C0, at C0's centre O0 (eq. 18's F0, M0), in C0's frame.
  // Bolted to the world, C0 never turns: its frame is the world's.
  const dJointFeedback& fb = o.mount_feedback;
  if (!o.base) {
    for (int a = 0; a < 3; ++a) {
      exact_.force[a] = fb.f1[a];
      exact_.moment[a] = fb.t1[a];
    }
  } else {
    dVector3 f, t, up;
    dBodyVectorFromWorld(o.body[0], fb.f1[0], fb.f1[1], fb.f1[2], f);
    dBodyVectorFromWorld(o.body[0], fb.t1[0], fb.t1[1], fb.t1[2], t);
    dBodyVectorFromWorld(o.body[0], 0.0, 1.0, 0.0, up);  // the inclinometer: exact, as the sensor
    for (int a = 0; a < 3; ++a) {
      exact_.force[a] = f[a];
      exact_.moment[a] = t[a];
      measurement_.up[a] = up[a];
    }
  }

  Measurement& m = measurement_;
  m.time += c.step_s;
  const SensorConfig& sc = c.sensor;
  for (int a = 0; a < 3; ++a) {
    m.wrench.force[a] =
        exact_.force[a] + sc.force_bias_N[a] + (sc.force_noise_N > 0 ? sc.force_noise_N * gaussian() : 0.0);
    m.wrench.moment[a] = exact_.moment[a] + sc.moment_bias_Nm[a] +
                         (sc.moment_noise_Nm > 0 ? sc.moment_noise_Nm * gaussian() : 0.0);
    // Incremental encoders count whole steps of the resolution.
    const double position = dJointGetSliderPosition(o.slider[a]);
    m.encoder[a] = std::round(position / sc.encoder_resolution_m) * sc.encoder_resolution_m;
    if (std::abs(position) >= c.actuator[a].stroke_m * (1.0 - 1e-6)) status |= kStatusStrokeLimit;
    if (motor_saturated_[a]) status |= kStatusForceSaturated;
  }
  m.trunk_angle = c.rotation_locked ? 0.0 : dJointGetHingeAngle(o.trunk);
  if (boards_[0].tick_missed()) status |= kStatusTickMissed;
  m.status = status;
  m.applied = held_target_;
  m.applied_known = true;
}

}  // namespace robian
