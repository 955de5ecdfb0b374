#include "plant/link/board_server.h"

#include <sodium.h>

#include <stdexcept>

#include "base/monotonic_clock.h"

namespace robian {
namespace {

std::array<std::uint8_t, 16> fresh_cookie_key() {
  if (sodium_init() < 0) throw std::runtime_error("robian-board: libsodium cannot be initialised");
  std::array<std::uint8_t, 16> key{};
  randombytes_buf(key.data(), key.size());  // a new one at each board run
  return key;
}

// The session checks each hello's command period against the torso's boards' tick.
BoardOptions with_tick(BoardOptions options, const TorsoConfig& torso) {
  options.command_tick_s = torso.command_period_s;
  return options;
}

}  // namespace

BoardServer::BoardServer(const PlantConfig& plant, const BoardOptions& options)
    : torso_config_(plant.torso),
      options_(options),
      plant_(make_plant(plant)),
      socket_(options.bind),
      pushes_(options.pushes ? PushSchedule(*options.pushes) : PushSchedule()),
      session_(with_tick(options, plant.torso), plant.torso.step_s, fresh_cookie_key(), *this, counters_) {
  if (options.pushes && options.client_pushes)
    throw std::invalid_argument("a board's pushes are either its own schedule's or its client's, not both");
  // Room for a few tens of milliseconds of a 200 000 a second flood, so that a board thread the
  // system did not schedule for a moment still finds its client's commands among it.
  socket_.set_receive_buffer(4 << 20);
}

std::string BoardServer::summary() const {
  std::string text;
  counters_.for_each([&](const char* name, const std::atomic<std::uint64_t>& value) {
    if (!text.empty()) text += ", ";
    text += std::to_string(value.load()) + " " + name;
  });
  return text;
}

void BoardServer::send(const link::Payload& p, const Endpoint& to) {
  std::uint8_t buffer[link::kMaxDatagram];
  const std::size_t n =
      link::encode(link::Message{++counter_, p}, options_.key ? &*options_.key : nullptr, buffer);
  socket_.send_to(to, {buffer, n});
}

// Reads in batches, one clock reading per batch: a datagram costs the board its share of one
// system call and its decoding. Each batch is timed when it is read, not at the step's start: the
// board may be stopped between the two (a loaded machine, SIGSTOP), and a command sent meanwhile
// would then look quicker than any real delivery and make every fresh command late.
void BoardServer::receive_all() {
  int left = options_.receive_budget;
  while (left > 0) {
    const std::size_t n = socket_.receive(batch_, 0);
    if (n == 0) return;
    ++counters_.receive_batches;
    const double now = monotonic_s();
    session_.note_clock(now, 0.0);
    for (std::size_t i = 0; i < n; ++i) session_.receive(batch_.datagram(i), batch_.from(i), now);
    left -= static_cast<int>(n);
  }
  ++counters_.receive_budget_hits;  // the rest waits for the next step
}

void BoardServer::run(const std::atomic<bool>& stop) {
  const double period = torso_config_.step_s;
  const auto tick_steps = static_cast<std::uint64_t>(torso_config_.steps_per_command());
  double base = monotonic_s();
  session_.note_clock(base, 0.0);
  for (std::uint64_t k = 0; !stop.load(std::memory_order_relaxed); ++k) {
    const double due = base + static_cast<double>(k) * period;
    sleep_until(due);
    const double now = monotonic_s();
    session_.note_clock(now, period);
    // The torso catches up after a stall, step by step; beyond the stop time it resumes from now
    // instead, as the robot's world would have gone on without its board.
    if (now - due > options_.watchdog_stop_s) base += now - due;
    receive_all();
    session_.step(now);
    const double t = plant_->measure().time;
    plant_->set_external_force(
        {ExternalForce::Body::kTrunk, options_.client_pushes ? session_.push() : pushes_.force_at(t)});
    // The torso's boards take their targets now: a tick with no new command is a missed one.
    if (k % tick_steps == 0 && !session_.command_tick()) plant_->miss_next_tick();
    Command targets;
    targets.target = session_.targets();
    plant_->advance(targets);
    const Measurement m = plant_->measure();
    link::Measurement out;
    out.board_time_s = m.time;
    out.force = m.wrench.force;
    out.moment = m.wrench.moment;
    out.encoder = m.encoder;
    out.up = m.up;
    out.status = m.status;
    session_.publish(out);
  }
}

}  // namespace robian
