// Plant benchmarks: one 1 kHz simulation step of the ODE torso (target: at most 20 us), with
// the masses moving and a push on, and of the biped with either of ODE's steps, the push schedule's lookup,
// and the oracle's planning.
#include <benchmark/benchmark.h>

#include <cmath>

#include "plant/biped_config.h"
#include "plant/link/link_protocol.h"
#include "plant/ode_biped.h"
#include "plant/ode_torso.h"
#include "plant/pushes.h"
#include "reference/reference_controllers.h"

namespace robian {
namespace {

void BM_TorsoStep(benchmark::State& state) {
  TorsoConfig config;
  config.sensor.force_noise_N = 0.05;
  OdeTorso torso(config);
  torso.set_external_force({ExternalForce::Body::kTrunk, {20.0, 0.0, -10.0}});
  long k = 0;
  for (auto _ : state) {
    Command cmd;
    const double t = 0.001 * static_cast<double>(k++);
    cmd.target = {0.05 * std::sin(6.0 * t), 0.02 * std::sin(4.0 * t), 0.05 * std::cos(5.0 * t)};
    torso.advance(cmd);
    benchmark::DoNotOptimize(torso.measure());
  }
}
BENCHMARK(BM_TorsoStep);

// One 1 kHz step of the biped standing (plant/ode_biped.h), the masses moving and a push on,
// with ODE's direct step (0) or its iterative one (1, 30 sweeps).
void BM_BipedStep(benchmark::State& state) {
  PlantConfig c = load_plant_config(ROBIAN_RESOURCES "/plant/robian-biped.json");
  c.legs->stepper = state.range(0) == 0 ? LegsConfig::Stepper::kExact : LegsConfig::Stepper::kIterative;
  OdeBiped biped(c.torso, *c.legs);
  biped.set_external_force({ExternalForce::Body::kTrunk, {8.0, 0.0, -5.0}});
  long k = 0;
  for (auto _ : state) {
    Command cmd;
    const double t = 0.001 * static_cast<double>(k++);
    cmd.target = {0.02 * std::sin(6.0 * t), 0.01 * std::sin(4.0 * t), 0.02 * std::cos(5.0 * t)};
    biped.advance(cmd);
    benchmark::DoNotOptimize(biped.measure());
  }
  state.SetLabel(state.range(0) == 0 ? "dWorldStep" : "dWorldQuickStep, 30 iterations");
}
BENCHMARK(BM_BipedStep)->Arg(0)->Arg(1);

void BM_PushLookup(benchmark::State& state) {
  PushScheduleConfig c;
  c.length_s = 1e5;
  c.phases = {PushPhase{}, PushPhase{Axis::kZ}};
  PushSchedule s(c);
  double t = 0.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(s.force_at(t));
    t += 0.001;
  }
}
BENCHMARK(BM_PushLookup);

// Planning the oracle over the paper's 120 s learning schedule (every push of every axis).
void BM_OraclePlanPaperSchedule(benchmark::State& state) {
  const TorsoConfig torso = load_torso_config(ROBIAN_RESOURCES "/plant/robian-torso.json");
  const PushSchedule schedule(load_push_schedule(ROBIAN_RESOURCES "/pushes/paper-learning.json"));
  for (auto _ : state) benchmark::DoNotOptimize(OracleController(torso, schedule.pushes()));
  state.counters["pushes"] = static_cast<double>(schedule.pushes().size());
}
BENCHMARK(BM_OraclePlanPaperSchedule)->Unit(benchmark::kMillisecond);

// Encoding and decoding one measurement datagram (target: at most 1 us), untagged and with the
// HMAC-SHA-256 tag.
void BM_LinkMeasurementRoundTrip(benchmark::State& state) {
  const bool keyed = state.range(0) != 0;
  link::Key key;
  key.bytes.fill(0x5A);
  link::Measurement m;
  m.seq = 1;
  m.force = {1.0, 127.5, -2.0};
  m.encoder = {0.01, 0.0, -0.02};
  std::uint8_t buffer[link::kMaxDatagram];
  link::Message out;
  std::uint64_t counter = 1;
  for (auto _ : state) {
    m.seq = counter;
    const std::size_t n = link::encode(link::Message{counter++, m}, keyed ? &key : nullptr, buffer);
    benchmark::DoNotOptimize(link::decode({buffer, n}, keyed ? &key : nullptr, out));
  }
  state.SetLabel(keyed ? "hmac" : "crc only");
}
BENCHMARK(BM_LinkMeasurementRoundTrip)->Arg(0)->Arg(1);

}  // namespace
}  // namespace robian

BENCHMARK_MAIN();
