#include "runtime/clocked_plant.h"

namespace robian {

ClockedPlant::ClockedPlant(std::unique_ptr<Plant> inner)
    : inner_(std::move(inner)), can_fall_(inner_->balance().has_value()), pushed_(inner_->disturbable()) {
  publish_current();
}

bool ClockedPlant::stand_up() {
  if (!can_fall_) return false;
  stand_up_requested_.store(true, std::memory_order_release);
  return true;
}

void ClockedPlant::set_disturbance(Disturbance disturbance) {
  disturbance_ = std::move(disturbance);
  publish_current();
}

// The push for the measurement's time is the one the next step applies: the order of a lockstep
// tick (measure, push at its time, command, advance).
void ClockedPlant::publish_current() {
  const Measurement m = inner_->measure();
  push_ = disturbance_ ? disturbance_(m.time) : std::array<double, 3>{};
  published_.publish(Sample{m, push_});
}

void ClockedPlant::step() {
  if (commands_.update()) command_ = commands_.front();
  if (stand_up_requested_.exchange(false, std::memory_order_acq_rel)) inner_->stand_up();
  if (pushed_) pushed_->set_external_force({ExternalForce::Body::kTrunk, push_});
  inner_->advance(command_);
  publish_current();
}

void ClockedPlant::reset() {
  inner_->reset();
  command_ = Command{};
  commands_.publish(Command{});
  commands_.update();  // (no thread steps the plant now: both ends are this one)
  publish_current();
}

Measurement ClockedPlant::measure() {
  published_.update();
  return published_.front().measurement;
}

}  // namespace robian
