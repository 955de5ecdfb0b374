#include "runtime/experiment_keys.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "base/enum_names.h"
#include "base/format.h"
#include "engine/replay.h"
#include "runtime/experiment_config.h"

namespace robian {
namespace {

using J = nlohmann::json;
using C = const ExperimentConfig&;
using K = KeyKind;
constexpr Applies kReplay = Applies::kReplay, kLoopModel = Applies::kLoopModel;

J document_path(C c, const char* key) {
  return c.document.is_object() && c.document.contains(key) ? c.document[key] : J(nullptr);
}
ReplaySettings replay_of(C c) { return c.controller.replay.value_or(ReplaySettings{}); }
double period(C c) { return c.schedule.propagation_period_s(); }
J learned_kinds(C c) {
  const LearnerSettings& s = c.controller.learner;
  return J{{"weights", s.learn_weights}, {"bias", s.learn_bias}, {"tau", s.learn_tau}};
}
J admittance_laws(C c) {  // [[M kg, B N s/m, K N/m], ...]
  J laws = J::array();
  for (const Admittance& a : c.reflex.admittances)
    laws.push_back({a.mass_kg, a.damping_Ns_per_m, a.stiffness_N_per_m});
  return laws;
}

std::vector<ExperimentKey> make_keys() {
  const ReplaySettings rd;
  const auto periods = [](int n) { return cat(n, " propagation periods"); };
  // One key a row or two, as a table reads:
  // clang-format off
  return {
    {.path = "seed", .kind = K::kInteger, .label = "seed", .lo = 0, .hi = 9007199254740992.0,
        .absent = "required", .value = [](C c) { return J(c.seed); }},
    {.path = "plant", .kind = K::kText, .label = "plant file (a torso or a biped)", .absent = "required",
        .value = [](C c) { return document_path(c, "plant"); }},
    {.path = "pushes", .kind = K::kText, .label = "learning push file", .absent = "required",
        .value = [](C c) { return document_path(c, "pushes"); }},
    {.path = "steer_pushes", .kind = K::kText, .label = "steering push file",
        .absent = "the learning push file (null too)",
        .value = [](C c) { return document_path(c, "steer_pushes"); }},

    {.path = "stages", .kind = K::kObject, .absent = "required"},
    {.path = "stages.stand_s", .label = "stand", .lo = 0, .hi = 1e5, .unit = "s", .decimals = 2,
        .absent = "required", .value = [](C c) { return J(c.stand_s); }},
    {.path = "stages.learn_s", .label = "learn", .lo = 0, .hi = 1e5, .open_lo = true, .unit = "s",
        .decimals = 2, .absent = "required", .value = [](C c) { return J(c.learn_s); }},
    {.path = "stages.steer_s", .label = "steer", .lo = 0, .hi = 1e5, .open_lo = true, .unit = "s",
        .decimals = 2, .absent = "required", .value = [](C c) { return J(c.steer_s); }},
    {.path = "stages.steer_quiet_s", .label = "steering: quiet first", .lo = 0, .hi = 1e5, .unit = "s",
        .decimals = 2, .absent = "1 (below steer_s)", .value = [](C c) { return J(c.steer_quiet_s); }},

    {.path = "periods", .kind = K::kObject, .absent = "required"},
    {.path = "periods.propagation_s", .label = "propagation period (a whole number of plant steps)", .lo = 0,
        .hi = 10, .open_lo = true, .unit = "s", .absent = "required",
        .value = [](C c) { return J(period(c)); }},
    {.path = "periods.learning_s", .label = "learning period (a whole number of propagation periods)",
        .lo = 0, .hi = 1000, .open_lo = true, .unit = "s", .absent = "required",
        .value = [](C c) { return J(c.schedule.learning_period_s()); }},

    {.path = "network", .kind = K::kObject, .absent = "required"},
    {.path = "network.topology", .kind = K::kList, .label = "[6 inputs, 0-500 hidden, 3 outputs]",
        .absent = "required", .value = [](C c) { return J{6, c.controller.spec.topology.hidden, 3}; }},
    {.path = "network.activation", .kind = K::kChoice, .label = "activation", .absent = "required",
        .choices = "tanh | logistic",
        .value = [](C c) { return J(to_string(c.controller.spec.activation)); }},
    {.path = "network.force_input", .kind = K::kChoice, .label = "force inputs", .absent = "measured",
        .choices = "measured | push_estimate",
        .value = [](C c) { return J(to_string(c.controller.force_input)); }},
    {.path = "network.init", .kind = K::kObject, .absent = "required"},
    {.path = "network.init.rule", .kind = K::kChoice, .label = "initialisation", .absent = "table3",
        .choices = "table3 | scaled", .value = [](C c) { return J(to_string(c.init.rule)); }},
    {.path = "network.init.weights", .kind = K::kList, .label = "initial weights [from, to] (table3)",
        .lo = -1e3, .hi = 1e3, .absent = "required with table3", .value = [](C c) {
        return J{c.init.weight_min, c.init.weight_max}; }},
    {.path = "network.init.gain", .label = "initial gain (scaled)", .lo = 0, .hi = 1e3, .open_lo = true,
        .absent = "required with scaled", .value = [](C c) { return J(c.init.gain); }},
    {.path = "network.init.bias", .kind = K::kList, .label = "initial biases [from, to]", .lo = -1e3,
        .hi = 1e3, .absent = "required", .value = [](C c) { return J{c.init.bias_min, c.init.bias_max}; }},
    {.path = "network.init.tau_min_s", .label = "initial T from", .lo = 0, .hi = 1e4, .unit = "s",
        .plain = [](ExperimentConfig& c) -> double& { return c.init.tau_min; }},
    {.path = "network.init.tau_max_s", .label = "initial T to", .lo = 0, .hi = 1e4, .open_lo = true,
        .lo_is_period = true, .unit = "s", .absent = "required",
        .value = [](C c) { return J(c.init.tau_max); }},

    {.path = "learning", .kind = K::kObject, .absent = "required"},
    {.path = "learning.eta", .label = "learning step eta (eq. 10)", .lo = 0, .hi = 1e3, .open_lo = true,
        .decimals = 6, .absent = "required", .value = [](C c) { return J(c.controller.learner.eta); }},
    {.path = "learning.window", .kind = K::kInteger, .label = "window W_T (at most max_window)", .lo = 1,
        .hi = 10000, .absent = "required", .value = [](C c) { return J(c.controller.learner.window); }},
    {.path = "learning.max_window", .kind = K::kInteger, .label = "max window (the history's size)", .lo = 1,
        .hi = 10000, .absent = "required", .value = [](C c) { return J(c.controller.max_window); }},
    {.path = "learning.clip_norm", .label = "clip the gradient's norm to (0: no clipping)", .lo = 0,
        .hi = 1e9, .plain = [](ExperimentConfig& c) -> double& { return c.controller.learner.clip_norm; }},
    {.path = "learning.position_cost", .label = "closed loop: cost on the encoders", .lo = 0, .hi = 1e6,
        .plain = [](ExperimentConfig& c) -> double& { return c.controller.position_cost; }},
    {.path = "learning.tau_min_s", .label = "learning: T_j at least", .lo = 0, .hi = 1e9, .unit = "s",
        .decimals = 4, .plain = [](ExperimentConfig& c) -> double& { return c.controller.learner.tau_min; }},
    {.path = "learning.tau_max_s", .label = "learning: T_j at most", .lo = 0, .hi = 1e9, .lo_is_period = true,
        .unit = "s", .absent = "10000", .value = [](C c) { return J(c.controller.learner.tau_max); }},
    {.path = "learning.eta_decay_s", .label = "eta / (1 + t / this) (0: constant)", .lo = 0, .hi = 1e9,
        .unit = "s", .decimals = 1, .absent = "0 (constant)", .value =
        [](C c) { return J(c.controller.learner.eta_decay_updates * c.schedule.learning_period_s()); }},
    {.path = "learning.average_s", .label = "steer with the parameters' average over (0: the last)", .lo = 0,
        .hi = 1e9, .unit = "s", .decimals = 1, .absent = "0 (no average)",
        .value = [](C c) { return J(c.controller.average_updates * c.schedule.learning_period_s()); }},
    {.path = "learning.beta1", .label = "normalized: beta1", .lo = 0, .hi = 0.999999, .decimals = 6,
        .plain = [](ExperimentConfig& c) -> double& { return c.controller.learner.beta1; }},
    {.path = "learning.beta2", .label = "normalized: beta2", .lo = 0, .hi = 0.999999, .decimals = 6,
        .plain = [](ExperimentConfig& c) -> double& { return c.controller.learner.beta2; }},
    {.path = "learning.step_rule", .kind = K::kChoice, .label = "step rule", .absent = "gradient",
        .choices = "gradient | normalized",
        .value = [](C c) { return J(to_string(c.controller.learner.step_rule)); }},
    {.path = "learning.learn", .kind = K::kObject, .label = "learning: learns",
        .absent = "all three (§3.2 learns weights, biases and T_j)", .value = learned_kinds},
    {.path = "learning.learn.weights", .kind = K::kBool, .label = "learn the weights",
        .absent = "required in learning.learn",
        .value = [](C c) { return J(c.controller.learner.learn_weights); }},
    {.path = "learning.learn.bias", .kind = K::kBool, .label = "learn the biases",
        .absent = "required in learning.learn",
        .value = [](C c) { return J(c.controller.learner.learn_bias); }},
    {.path = "learning.learn.tau", .kind = K::kBool, .label = "learn the time constants",
        .absent = "required in learning.learn",
        .value = [](C c) { return J(c.controller.learner.learn_tau); }},

    {.path = "learning.guard", .kind = K::kObject, .absent = "every guard off"},
    {.path = "learning.guard.window_s", .label = "guard: window (0: off; else at least a period)", .lo = 0,
        .hi = 1e6, .unit = "s", .absent = "0 (off)",
        .value = [](C c) { return J(c.controller.guard_window_s); }},
    {.path = "learning.guard.revert_above", .label = "guard: back to the best set when a window is worse x",
        .lo = 0, .hi = 1e6, .open_lo = true,
        .plain = [](ExperimentConfig& c) -> double& { return c.controller.guard_revert_above; }},
    {.path = "learning.guard.trip_window_s", .label = "trip: window (0: off; else at least a period)",
        .lo = 0, .hi = 1e6, .unit = "s", .absent = "0 (off)",
        .value = [](C c) { return J(c.controller.trip_window_s); }},
    {.path = "learning.guard.trip_above", .label = "trip: above x the estimate without control", .lo = 0,
        .hi = 1e6, .open_lo = true,
        .plain = [](ExperimentConfig& c) -> double& { return c.controller.trip_above; }},
    {.path = "learning.guard.trip_floor_N", .label = "trip: and above this RMS force", .lo = 0, .hi = 1e6,
        .open_lo = true, .unit = "N",
        .plain = [](ExperimentConfig& c) -> double& { return c.controller.trip_floor_N; }},
    {.path = "learning.guard.oscillation_s", .label = "oscillation watch: active for (0: off)", .lo = 0,
        .hi = 1e6, .unit = "s", .decimals = 2, .absent = "0 (off; else at least 0.5 s)",
        .value = [](C c) { return J(c.controller.oscillation_s); }},
    {.path = "learning.guard.oscillation_N", .label = "oscillation watch: change above", .lo = 0, .hi = 1e6,
        .open_lo = true, .unit = "N",
        .plain = [](ExperimentConfig& c) -> double& { return c.controller.oscillation_N; }},
    {.path = "learning.guard.retry_s", .label = "guard: retry after a hold (0: never; needs replay)", .lo = 0,
        .hi = 1e6, .unit = "s", .decimals = 2, .applies = kReplay, .absent = "0 (never)",
        .value = [](C c) { return J(c.controller.retry_s); }},
    {.path = "learning.guard.fall_trip", .kind = K::kBool,
        .label = "fall trip: a fall under the network holds it (a biped)", .absent = "false",
        .value = [](C c) { return J(c.controller.fall_trip); }},

    {.path = "learning.replay", .kind = K::kObject, .label = "replay (learning in imagination)",
        .absent = "off (needs error.mode closed_loop and network.force_input push_estimate)"},
    {.path = "learning.replay.enabled", .kind = K::kBool, .label = "replay: on", .absent = "true",
        .value = [](C c) { return J(c.controller.replay.has_value()); }},
    {.path = "learning.replay.onset_N", .label = "replay: onset", .lo = 0, .hi = 1e6, .open_lo = true,
        .unit = "N", .decimals = 2, .applies = kReplay,
        .absent = cat(rd.onset_threshold, " x error.force_scale_N"),
        .value = [](C c) { return J(replay_of(c).onset_threshold * c.controller.force_scale_N); }},
    {.path = "learning.replay.warmup_s", .label = "replay: warm-up", .lo = 0, .hi = 1e5, .unit = "s",
        .applies = kReplay, .absent = periods(rd.warmup_steps),
        .value = [](C c) { return J(replay_of(c).warmup_steps * period(c)); }},
    {.path = "learning.replay.episode_s", .label = "replay: episode", .lo = 0, .hi = 1e5, .unit = "s",
        .applies = kReplay, .absent = periods(rd.episode_steps),
        .value = [](C c) { return J(replay_of(c).episode_steps * period(c)); }},
    {.path = "learning.replay.release_s", .label = "replay: release", .lo = 0, .hi = 1e5, .unit = "s",
        .applies = kReplay, .absent = periods(rd.release_steps),
        .value = [](C c) { return J(replay_of(c).release_steps * period(c)); }},
    {.path = "learning.replay.follow_s", .label = "replay: follow-through", .lo = 0, .hi = 1e5, .unit = "s",
        .applies = kReplay, .absent = "0 (fixed episodes)",
        .value = [](C c) { return J(replay_of(c).follow_steps * period(c)); }},
    {.path = "learning.replay.quiet_every_s", .label = "replay: a quiet episode every", .lo = 0, .hi = 1e5,
        .unit = "s", .applies = kReplay, .absent = periods(rd.quiet_every),
        .value = [](C c) { return J(replay_of(c).quiet_every * period(c)); }},
    {.path = "learning.replay.capacity", .kind = K::kInteger, .label = "replay: episodes per class", .lo = 1,
        .hi = 1000, .applies = kReplay, .absent = cat(rd.capacity),
        .value = [](C c) { return J(replay_of(c).capacity); }},
    {.path = "learning.replay.holdout_capacity", .kind = K::kInteger, .label = "replay: held out per class",
        .lo = 1, .hi = 1000, .applies = kReplay, .absent = cat(rd.holdout_capacity),
        .value = [](C c) { return J(replay_of(c).holdout_capacity); }},
    {.path = "learning.replay.holdout_every", .kind = K::kInteger, .label = "replay: hold out every", .lo = 2,
        .hi = 1000, .applies = kReplay, .absent = cat(rd.holdout_every),
        .value = [](C c) { return J(replay_of(c).holdout_every); }},
    {.path = "learning.replay.batch", .kind = K::kInteger, .label = "replay: minibatch", .lo = 1, .hi = 1000,
        .applies = kReplay, .absent = cat(rd.batch), .value = [](C c) { return J(replay_of(c).batch); }},
    {.path = "learning.replay.steps_per_period", .kind = K::kInteger, .label = "replay: steps per period",
        .lo = 1, .hi = 1000, .applies = kReplay, .absent = cat(rd.steps_per_period),
        .value = [](C c) { return J(replay_of(c).steps_per_period); }},
    {.path = "learning.replay.eta", .label = "replay: eta", .lo = 0, .hi = 1e3, .open_lo = true,
        .decimals = 6, .applies = kReplay, .absent = cat(rd.eta),
        .value = [](C c) { return J(replay_of(c).eta); }},
    {.path = "learning.replay.eta_min", .label = "replay: eta at least (at most eta)", .lo = 0, .hi = 1e3,
        .open_lo = true, .decimals = 8, .applies = kReplay, .absent = cat(rd.eta_min, " (eta if less)"),
        .value = [](C c) { return J(replay_of(c).eta_min); }},
    {.path = "learning.replay.shrink", .label = "replay: eta x after a rejection (below 1)", .lo = 0, .hi = 1,
        .open_lo = true, .applies = kReplay, .absent = cat(rd.shrink),
        .value = [](C c) { return J(replay_of(c).shrink); }},
    {.path = "learning.replay.grow", .label = "replay: eta x after an acceptance", .lo = 1, .hi = 10,
        .applies = kReplay, .absent = cat(rd.grow), .value = [](C c) { return J(replay_of(c).grow); }},
    {.path = "learning.replay.limit_fraction", .label = "replay: stroke penalty beyond", .lo = 0, .hi = 10,
        .open_lo = true, .applies = kReplay, .absent = cat(rd.limit_fraction),
        .value = [](C c) { return J(replay_of(c).limit_fraction); }},
    {.path = "learning.replay.limit_cost", .label = "replay: stroke penalty", .lo = 0, .hi = 1e9,
        .decimals = 1, .applies = kReplay, .absent = cat(rd.limit_cost),
        .value = [](C c) { return J(replay_of(c).limit_cost); }},
    {.path = "learning.replay.online_step", .kind = K::kBool, .label = "replay: keep the on-line step",
        .applies = kReplay, .absent = rd.online_step ? "true" : "false",
        .value = [](C c) { return J(replay_of(c).online_step); }},
    {.path = "learning.replay.mirror", .kind = K::kBool, .label = "replay: mirrored pushes too",
        .applies = kReplay, .absent = rd.mirror ? "true" : "false",
        .value = [](C c) { return J(replay_of(c).mirror); }},
    {.path = "learning.replay.acceptance", .kind = K::kBool, .label = "replay: held-out acceptance test",
        .applies = kReplay, .absent = rd.acceptance ? "true" : "false",
        .value = [](C c) { return J(replay_of(c).acceptance); }},
    {.path = "learning.replay.deadline_fraction", .label = "replay: real-time deadline (of the period)",
        .lo = 0, .hi = 1, .open_lo = true, .applies = kReplay, .absent = cat(rd.deadline_fraction),
        .value = [](C c) { return J(replay_of(c).deadline_fraction); }},

    {.path = "error", .kind = K::kObject, .absent = "required"},
    {.path = "error.mode", .kind = K::kChoice, .label = "error injection", .absent = "required",
        .choices = "paper | sensitivity | closed_loop",
        .value = [](C c) { return J(to_string(c.controller.error_mode)); }},
    {.path = "error.compare_with", .kind = K::kChoice, .label = "compare with (another mode, run after)",
        .absent = "none (null too)", .choices = "paper | sensitivity | closed_loop",
        .value = [](C c) { return c.compare_mode ? J(to_string(*c.compare_mode)) : J(nullptr); }},
    {.path = "error.gain", .kind = K::kList, .label = "gains [X, Y, Z]", .lo = -1e6, .hi = 1e6,
        .absent = "required", .value = [](C c) {
        return J{c.controller.error_gain[0], c.controller.error_gain[1], c.controller.error_gain[2]}; }},
    {.path = "error.force_scale_N", .label = "force input scale", .lo = 0, .hi = 1e6, .open_lo = true,
        .unit = "N", .decimals = 1, .absent = "required",
        .value = [](C c) { return J(c.controller.force_scale_N); }},
    {.path = "error.model", .kind = K::kObject, .absent = "the plant file's torso"},
    {.path = "error.model.mass_scale", .label = "loop model: mass x", .lo = 0.1, .hi = 10,
        .applies = kLoopModel, .plain = [](ExperimentConfig& c) -> double& { return c.model_mass_scale; }},
    {.path = "error.model.bandwidth_scale", .label = "loop model: bandwidth x", .lo = 0.1, .hi = 10,
        .applies = kLoopModel,
        .plain = [](ExperimentConfig& c) -> double& { return c.model_bandwidth_scale; }},
    {.path = "error.model.delay_s", .label = "loop model: command delay (whole plant steps)", .lo = 0,
        .hi = 1, .unit = "s", .decimals = 4, .applies = kLoopModel, .absent = "the plant file's delay",
        .value = [](C c) { return J(c.model_delay_s.value_or(c.torso.command_delay_s)); }},
    {.path = "error.model.identify_delay", .kind = K::kBool, .label = "identify the delay while standing",
        .applies = kLoopModel, .absent = "false", .value = [](C c) { return J(c.identify_delay); }},
    {.path = "error.model.identify_loop", .kind = K::kBool,
        .label = "identify the delay, bandwidths and masses while standing", .applies = kLoopModel,
        .absent = "false", .value = [](C c) { return J(c.identify_loop); }},

    {.path = "reflex", .kind = K::kObject, .absent = "the reflex's defaults"},
    {.path = "reflex.memory_s", .label = "reflex: memory", .lo = 0, .hi = 10, .lo_is_period = true,
        .unit = "s", .plain = [](ExperimentConfig& c) -> double& { return c.reflex.memory_s; }},
    {.path = "reflex.limit_fraction", .label = "reflex: within this of the limits", .lo = 0, .hi = 1,
        .open_lo = true, .plain = [](ExperimentConfig& c) -> double& { return c.reflex.limit_fraction; }},
    {.path = "reflex.impulse_window_s", .label = "reflex: impulse window", .lo = 0, .hi = 10,
        .lo_is_period = true, .unit = "s",
        .plain = [](ExperimentConfig& c) -> double& { return c.reflex.impulse_window_s; }},
    {.path = "reflex.saturations_N", .kind = K::kList, .label = "reflex: saturations (N, at most 16)",
        .absent = "none", .value = [](C c) { return J(c.reflex.saturations_N); }},
    {.path = "reflex.impulse_levels_Ns", .kind = K::kList,
        .label = "reflex: impulse levels (N s, at most 16)", .absent = "[0.25, 0.5, 1]",
        .value = [](C c) { return J(c.reflex.impulse_levels_Ns); }},
    {.path = "reflex.admittances", .kind = K::kList, .label = "reflex: admittances [[M, B, K], ...]",
        .absent = "none", .value = admittance_laws},
  };
  // clang-format on
}

std::string number_text(double v) {
  std::ostringstream s;
  s << std::setprecision(16) << v;
  return s.str();
}

}  // namespace

constexpr EnumNames<KeyKind, 7> kKinds{"key kind",
                                       {{{KeyKind::kObject, "object"},
                                         {KeyKind::kNumber, "number"},
                                         {KeyKind::kInteger, "integer"},
                                         {KeyKind::kBool, "boolean"},
                                         {KeyKind::kText, "text"},
                                         {KeyKind::kChoice, "choice"},
                                         {KeyKind::kList, "list"}}}};
std::string_view to_string(KeyKind kind) { return kKinds.name(kind); }

std::span<const ExperimentKey> experiment_keys() {
  static const std::vector<ExperimentKey> keys = make_keys();
  return keys;
}

const ExperimentKey* find_experiment_key(std::string_view path) {
  for (const ExperimentKey& k : experiment_keys())
    if (k.path == path) return &k;
  return nullptr;
}

std::vector<std::string_view> experiment_key_children(std::string_view parent) {
  std::vector<std::string_view> out;
  for (const ExperimentKey& k : experiment_keys())
    if (k.parent() == parent) out.push_back(k.leaf());
  return out;
}

std::string_view ExperimentKey::parent() const {
  const auto dot = path.rfind('.');
  return dot == std::string_view::npos ? std::string_view() : path.substr(0, dot);
}

std::string_view ExperimentKey::leaf() const {
  const auto dot = path.rfind('.');
  return dot == std::string_view::npos ? path : path.substr(dot + 1);
}

double ExperimentKey::plain_default() const {
  static ExperimentConfig defaults;  // only ever read
  return plain ? plain(defaults) : 0.0;
}

nlohmann::json key_value(const ExperimentKey& k, const ExperimentConfig& c) {
  // The field is only read: its accessor serves the reader's writes as well.
  if (k.plain) return J(k.plain(const_cast<ExperimentConfig&>(c)));
  return k.value ? k.value(c) : J(nullptr);
}

std::string range_text(const ExperimentKey& k) {
  if (k.kind != KeyKind::kNumber && k.kind != KeyKind::kInteger && !(k.kind == KeyKind::kList && k.hi > k.lo))
    return {};
  const std::string lo = k.lo_is_period ? "the propagation period" : number_text(k.lo);
  return cat(k.open_lo ? "]" : "[", lo, ", ", number_text(k.hi), "]");
}

std::string experiment_keys_markdown() {
  std::ostringstream s;
  s << "| key | kind | range | unit | when absent | what it is |\n|---|---|---|---|---|---|\n";
  for (const ExperimentKey& k : experiment_keys()) {
    const std::string kind =
        k.kind == KeyKind::kChoice ? cat("choice: ", k.choices) : std::string(to_string(k.kind));
    const std::string absent = k.plain ? number_text(k.plain_default()) : k.absent;
    std::string applies;
    if (k.applies == Applies::kReplay) applies = " (with replay)";
    if (k.applies == Applies::kLoopModel) applies = " (with a loop model)";
    s << "| `" << k.path << "` | " << kind << " | " << range_text(k) << " | " << k.unit << " | " << absent
      << " | " << k.label << applies << " |\n";
  }
  return s.str();
}

}  // namespace robian
