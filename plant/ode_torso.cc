#include "plant/ode_torso.h"

#include <ode/ode.h>

namespace robian {

OdeTorso::OdeTorso(const TorsoConfig& config) : trunk_(config) { reset(); }

OdeTorso::~OdeTorso() = default;

void OdeTorso::reset() {
  const TorsoConfig& c = trunk_.config();
  world_ = std::make_unique<OdeWorld>();
  dWorldSetGravity(world_->id(), 0.0, -c.gravity, 0.0);
  // Nearly rigid constraints: the sensor mount must not sag, or eq. 18 would not hold.
  dWorldSetCFM(world_->id(), 1e-10);
  dWorldSetERP(world_->id(), 0.2);
  trunk_.build(world_->id(), nullptr, {0.0, 0.0, 0.0});
}

void OdeTorso::set_external_force(const ExternalForce& f) { trunk_.set_external_force(f); }

void OdeTorso::clear_external_forces() { trunk_.clear_external_forces(); }

void OdeTorso::advance(const Command& command) {
  init_ode_for_this_thread();
  const std::uint32_t status = trunk_.before_step(command);
  dWorldStep(world_->id(), trunk_.config().step_s);
  trunk_.after_step(status);
}

}  // namespace robian
