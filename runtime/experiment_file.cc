// Reading and checking an experiment file (docs/experiment.md, "Configuration"), and the
// controller settings an experiment implies: one place for the CLI, the workbench and the tests.
#include <cmath>
#include <stdexcept>
#include <string>

#include "base/format.h"
#include "base/json_config.h"
#include "runtime/controller_parts.h"
#include "runtime/experiment_config.h"
#include "runtime/references.h"

namespace robian {

ControllerConfig controller_config(const ExperimentConfig& c, ErrorMode mode) {
  ControllerConfig k = c.controller;
  k.error_mode = mode;
  if (mode != ErrorMode::kClosedLoop) {
    k.replay.reset();  // replay imagines through the closed-loop model
    k.retry_s = 0.0;   // and a retry's set is what replay learnt while held
  }
  k.spec.dt = c.schedule.propagation_period_s();
  k.sensor_steps_per_propagation = c.schedule.sensor_per_propagation;
  k.weight_N = c.torso.total_mass() * c.torso.gravity;
  for (int a = 0; a < 3; ++a) k.stroke_m[a] = c.torso.actuator[a].stroke_m;
  k.loop_model = experiment_torso(c);
  for (int a = 0; a < 3; ++a) {
    k.loop_model.mass[a] *= c.model_mass_scale;
    k.loop_model.actuator[a].bandwidth_hz *= c.model_bandwidth_scale;
  }
  if (c.model_delay_s) k.loop_model.command_delay_s = *c.model_delay_s;
  return k;
}

void ExperimentConfig::validate() const {
  torso.validate();
  pushes.validate();
  if (steer_pushes) steer_pushes->validate();
  controller.validate();
  init.validate(schedule.propagation_period_s());
  schedule.validate();
  auto positive = [](const char* what, double v) {
    if (!(v > 0) || !std::isfinite(v)) throw std::invalid_argument(cat(what, ": ", v, ": must be > 0"));
  };
  if (!(stand_s >= 0) || !std::isfinite(stand_s))
    throw std::invalid_argument(cat("stages.stand_s: ", stand_s, ": must be >= 0"));
  positive("stages.learn_s", learn_s);
  positive("stages.steer_s", steer_s);
  positive("learning_curve_window_s", learning_curve_window_s);
  if (!(steer_quiet_s >= 0) || steer_quiet_s >= steer_s)
    throw std::invalid_argument(cat("stages.steer_quiet_s: ", steer_quiet_s, ": must be in [0, steer_s)"));
  if (std::abs(schedule.sensor_period_s - torso.step_s) > 1e-12)
    throw std::invalid_argument("the schedule's sensor period must be the plant's step");
  ReflexOptions r = reflex;
  r.period_s = schedule.propagation_period_s();
  r.validate();
}

void set_setting(nlohmann::json& document, std::string_view key_path, nlohmann::json value) {
  auto refuse = [&] {
    throw std::invalid_argument(cat("setting ", key_path, ": not a key path of objects"));
  };
  // Checked whole before anything is made: a refused path changes nothing.
  if (key_path.empty() || key_path.front() == '.' || key_path.back() == '.' ||
      key_path.find("..") != std::string_view::npos)
    refuse();
  nlohmann::json* at = &document;
  for (std::size_t start = 0;;) {
    const std::size_t dot = key_path.find('.', start);
    const std::string key(key_path.substr(start, dot == std::string_view::npos ? dot : dot - start));
    if (!at->is_object()) refuse();  // only ever an existing value: what is made is an object
    if (dot == std::string_view::npos) {
      (*at)[key] = std::move(value);
      return;
    }
    if (!at->contains(key)) (*at)[key] = nlohmann::json::object();
    at = &(*at)[key];
    start = dot + 1;
  }
}

void ExperimentConfig::reseed(std::uint64_t s) {
  seed = s;
  pushes.seed = s;
  if (steer_pushes) steer_pushes->seed = s;
  if (document.is_object()) document["seed"] = s;
}

ExperimentConfig with_settings(const ExperimentConfig& base, const Settings& settings) {
  if (settings.empty()) return base;  // nothing to read again
  nlohmann::json document = base.document;
  for (const auto& [key_path, value] : settings) set_setting(document, key_path, value);
  return parse_experiment(document, base.source);
}

ExperimentConfig load_experiment(const std::filesystem::path& path) {
  return parse_experiment(ConfigReader::load(path), path);
}

ExperimentConfig parse_experiment(const nlohmann::json& root, const std::filesystem::path& path) {
  const ConfigReader r(path.filename());
  r.header(root, "robian-experiment", 1);
  r.only_keys(root, "",
              {"comment", "seed", "plant", "pushes", "steer_pushes", "stages", "periods", "network",
               "learning", "error", "reflex"});
  ExperimentConfig c;
  c.source = path;
  c.seed = static_cast<std::uint64_t>(r.integer(root, "", "seed", 0, std::int64_t{1} << 53));
  const auto dir = path.parent_path();
  // The files it names are read here; their errors say which key of this file named them.
  auto named = [&](const char* key, auto load) {
    const std::string file = r.string(root, "", key);
    try {
      return load(dir / file);
    } catch (const std::exception& e) {
      throw FileError(path, cat(key, " (", file, "): ", e.what()));
    }
  };
  const PlantConfig plant =
      named("plant", [](const std::filesystem::path& p) { return load_plant_config(p); });
  c.torso = plant.torso;
  c.legs = plant.legs;
  c.pushes = named("pushes", [](const std::filesystem::path& p) { return load_push_schedule(p); });
  const bool steer_pushes = root.contains("steer_pushes") && !root["steer_pushes"].is_null();
  if (steer_pushes)
    c.steer_pushes =
        named("steer_pushes", [](const std::filesystem::path& p) { return load_push_schedule(p); });
  c.document = root;
  auto absolute = [&](const char* key) {
    c.document[key] =
        std::filesystem::absolute(dir / root[key].get<std::string>()).lexically_normal().string();
  };
  absolute("plant");
  absolute("pushes");
  if (steer_pushes) absolute("steer_pushes");
  c.pushes.seed = c.seed;
  if (c.steer_pushes) c.steer_pushes->seed = c.seed;

  const auto& stages = r.object(root, "", "stages");
  r.only_keys(stages, "stages", {"stand_s", "learn_s", "steer_s", "steer_quiet_s"});
  c.stand_s = r.number(stages, "stages", "stand_s", 0.0, 1e5);
  c.learn_s = r.number(stages, "stages", "learn_s", 0.0, 1e5, true);
  c.steer_s = r.number(stages, "stages", "steer_s", 0.0, 1e5, true);
  c.steer_quiet_s = r.number_or(stages, "stages", "steer_quiet_s", 1.0, 0.0, 1e5);
  if (c.steer_quiet_s >= c.steer_s)
    r.fail("stages.steer_quiet_s", cat(c.steer_quiet_s, ": must be below steer_s"));

  // Periods must be whole multiples: the sensor runs at the plant's step, P at a multiple of
  // it, learning at a multiple of P.
  const auto& periods = r.object(root, "", "periods");
  r.only_keys(periods, "periods", {"propagation_s", "learning_s"});
  const double sensor = c.torso.step_s;
  const double propagation = r.number(periods, "periods", "propagation_s", 0.0, 10.0, true);
  const double learning = r.number(periods, "periods", "learning_s", 0.0, 1000.0, true);
  auto multiple = [&](const char* field, double value, double of, const char* of_name) {
    const double ratio = value / of;
    if (std::abs(ratio - std::round(ratio)) > 1e-9 * std::max(1.0, ratio) || std::round(ratio) < 1)
      r.fail(cat("periods.", field), cat(value, ": not a whole multiple of the ", of_name, " (", of, " s)"));
    return static_cast<int>(std::lround(ratio));
  };
  c.schedule.sensor_period_s = sensor;
  c.schedule.sensor_per_propagation = multiple("propagation_s", propagation, sensor, "sensor period");
  c.schedule.propagation_per_learning = multiple("learning_s", learning, propagation, "propagation period");

  const auto& network = r.object(root, "", "network");
  r.only_keys(network, "network", {"topology", "activation", "init", "force_input"});
  if (network.contains("force_input")) {
    try {
      c.controller.force_input = parse_force_input(r.string(network, "network", "force_input"));
    } catch (const std::invalid_argument& ex) {
      r.fail("network.force_input", ex.what());
    }
  }
  const auto& topology = network.contains("topology") ? network["topology"] : nlohmann::json();
  if (!topology.is_array() || topology.size() != 3 || !topology[0].is_number_integer() ||
      !topology[1].is_number_integer() || !topology[2].is_number_integer())
    r.fail("network.topology", cat(topology.dump(), ": expected [inputs, hidden, outputs]"));
  // Read wide, so that a value beyond int's range is refused rather than wrapped (an unsigned
  // beyond int64 reads negative: refused too).
  const std::int64_t inputs = topology[0].get<std::int64_t>(), hidden = topology[1].get<std::int64_t>(),
                     outputs = topology[2].get<std::int64_t>();
  if (inputs != 6 || outputs != 3 || hidden < 0 || hidden > 500)
    r.fail("network.topology",
           cat(topology.dump(), ": the torso needs 6 inputs, 0-500 hidden and 3 outputs"));
  c.controller.spec.topology = Topology{6, static_cast<int>(hidden), 3};
  c.controller.spec.activation = r.checked(
      "network.activation", [&] { return parse_activation(r.string(network, "network", "activation")); });
  c.controller.spec.dt = propagation;
  const auto& init = r.object(network, "network", "init");
  r.only_keys(init, "network.init", {"rule", "weights", "gain", "bias", "tau_min_s", "tau_max_s"});
  if (init.contains("rule")) {
    c.init.rule = r.checked("network.init.rule",
                            [&] { return parse_init_rule(r.string(init, "network.init", "rule")); });
  }
  if (c.init.rule == InitRule::kTable3) {
    const auto w = r.range(init, "network.init", "weights", -1e3, 1e3);
    c.init.weight_min = w[0];
    c.init.weight_max = w[1];
  } else {
    c.init.gain = r.number(init, "network.init", "gain", 0.0, 1e3, true);
  }
  const auto b = r.range(init, "network.init", "bias", -1e3, 1e3);
  c.init.tau_min = r.number_or(init, "network.init", "tau_min_s", 0.0, 0.0, 1e4);
  c.init.bias_min = b[0];
  c.init.bias_max = b[1];
  c.init.tau_max = r.number(init, "network.init", "tau_max_s", propagation, 1e4, true);

  const auto& learning_json = r.object(root, "", "learning");
  r.only_keys(learning_json, "learning",
              {"eta", "window", "max_window", "clip_norm", "tau_min_s", "tau_max_s", "learn", "step_rule",
               "position_cost", "eta_decay_s", "beta1", "beta2", "guard", "average_s", "replay"});
  LearnerSettings& s = c.controller.learner;
  s.eta = r.number(learning_json, "learning", "eta", 0.0, 1e3, true);
  c.controller.max_window = static_cast<int>(r.integer(learning_json, "learning", "max_window", 1, 10000));
  s.window = static_cast<int>(r.integer(learning_json, "learning", "window", 1, 10000));
  if (s.window > c.controller.max_window)
    r.fail("learning.window",
           cat(s.window, ": larger than the history (max_window = ", c.controller.max_window, ")"));
  s.clip_norm = r.number_or(learning_json, "learning", "clip_norm", 0.0, 0.0, 1e9);
  c.controller.position_cost = r.number_or(learning_json, "learning", "position_cost", 0.0, 0.0, 1e6);
  s.tau_min = r.number_or(learning_json, "learning", "tau_min_s", 0.0, 0.0, 1e9);
  s.eta_decay_updates = r.number_or(learning_json, "learning", "eta_decay_s", 0.0, 0.0, 1e9) / learning;
  if (learning_json.contains("guard")) {
    const auto& guard = r.object(learning_json, "learning", "guard");
    r.only_keys(guard, "learning.guard",
                {"window_s", "revert_above", "trip_window_s", "trip_above", "oscillation_s", "oscillation_N",
                 "retry_s"});
    // A window is 0 (off) or at least one propagation period.
    const auto window = [&](const char* key, const char* off) {
      const double w = r.number_or(guard, "learning.guard", key, 0.0, 0.0, 1e6);
      if (w > 0 && w < propagation)
        r.checked(cat("learning.guard.", key), [&] {
          throw std::invalid_argument(
              cat(w, " s: shorter than the propagation period (", propagation, " s); 0 turns ", off, " off"));
        });
      return w;
    };
    c.controller.guard_window_s = window("window_s", "the guard's windows");
    c.controller.guard_revert_above =
        r.number_or(guard, "learning.guard", "revert_above", 1.0, 0.0, 1e6, true);
    c.controller.trip_window_s = window("trip_window_s", "the trip");
    c.controller.trip_above = r.number_or(guard, "learning.guard", "trip_above", 10.0, 0.0, 1e6, true);
    c.controller.oscillation_s = r.number_or(guard, "learning.guard", "oscillation_s", 0.0, 0.0, 1e6);
    if (c.controller.oscillation_s > 0 && c.controller.oscillation_s < OscillationWatch::kSlice_s)
      r.fail("learning.guard.oscillation_s", cat(c.controller.oscillation_s, " s: at least one slice of ",
                                                 OscillationWatch::kSlice_s, " s; 0 turns the watch off"));
    c.controller.oscillation_N = r.number_or(guard, "learning.guard", "oscillation_N", 1.0, 0.0, 1e6, true);
    c.controller.retry_s = window("retry_s", "the retries");
  }
  c.controller.average_updates =
      r.number_or(learning_json, "learning", "average_s", 0.0, 0.0, 1e9) / learning;
  s.beta1 = r.number_or(learning_json, "learning", "beta1", s.beta1, 0.0, 0.999999);
  s.beta2 = r.number_or(learning_json, "learning", "beta2", s.beta2, 0.0, 0.999999);
  if (learning_json.contains("step_rule")) {
    s.step_rule = r.checked("learning.step_rule", [&] {
      return parse_step_rule(r.string(learning_json, "learning", "step_rule"));
    });
  }
  s.tau_max = r.number_or(learning_json, "learning", "tau_max_s", 1e4, propagation, 1e9);
  if (learning_json.contains("learn")) {
    const auto& learn = r.object(learning_json, "learning", "learn");
    r.only_keys(learn, "learning.learn", {"weights", "bias", "tau"});
    s.learn_weights = r.boolean(learn, "learning.learn", "weights");
    s.learn_bias = r.boolean(learn, "learning.learn", "bias");
    s.learn_tau = r.boolean(learn, "learning.learn", "tau");
  }

  const auto& error = r.object(root, "", "error");
  r.only_keys(error, "error", {"mode", "compare_with", "gain", "force_scale_N", "model"});
  if (error.contains("model")) {  // the loop model's error, for studies: it scales the torso file's
    const auto& model = r.object(error, "error", "model");
    r.only_keys(model, "error.model",
                {"mass_scale", "bandwidth_scale", "delay_s", "identify_delay", "identify_loop"});
    if (model.contains("identify_delay"))
      c.identify_delay = r.boolean(model, "error.model", "identify_delay");
    if (model.contains("identify_loop")) c.identify_loop = r.boolean(model, "error.model", "identify_loop");
    c.model_mass_scale = r.number_or(model, "error.model", "mass_scale", 1.0, 0.1, 10.0);
    c.model_bandwidth_scale = r.number_or(model, "error.model", "bandwidth_scale", 1.0, 0.1, 10.0);
    if (model.contains("delay_s")) {
      c.model_delay_s = r.number(model, "error.model", "delay_s", 0.0, 1.0);
      TorsoConfig delayed = c.torso;
      delayed.command_delay_s = *c.model_delay_s;
      r.checked("error.model.delay_s", [&] { delayed.validate(); });
    }
  }
  try {
    c.controller.error_mode = parse_error_mode(r.string(error, "error", "mode"));
    if (error.contains("compare_with") && !error["compare_with"].is_null())
      c.compare_mode = parse_error_mode(r.string(error, "error", "compare_with"));
  } catch (const std::invalid_argument& e) {
    r.fail("error.mode", e.what());
  }
  if (c.compare_mode == c.controller.error_mode) c.compare_mode.reset();
  c.controller.error_gain = r.vector3(error, "error", "gain", -1e6, 1e6);
  c.controller.force_scale_N = r.number(error, "error", "force_scale_N", 0.0, 1e6, true);
  if (learning_json.contains("replay")) {
    // Learning in imagination (engine/replay.h): times in seconds, the onset in newtons.
    const auto& replay = r.object(learning_json, "learning", "replay");
    const std::string where = "learning.replay";
    r.only_keys(replay, where,
                {"comment",    "enabled",           "onset_N",    "warmup_s",         "episode_s",
                 "release_s",  "quiet_every_s",     "capacity",   "holdout_capacity", "holdout_every",
                 "batch",      "steps_per_period",  "eta",        "eta_min",          "shrink",
                 "grow",       "limit_fraction",    "limit_cost", "online_step",      "mirror",
                 "acceptance", "deadline_fraction", "follow_s"});
    if (!replay.contains("enabled") || r.boolean(replay, where, "enabled")) {
      ReplaySettings p;
      auto steps = [&](const char* key, int fallback, int least) {
        const double seconds = r.number_or(replay, where, key, fallback * propagation, 0.0, 1e5);
        const long n = std::lround(seconds / propagation);
        if (n < least ||
            std::abs(static_cast<double>(n) * propagation - seconds) > 1e-9 * std::max(1.0, seconds))
          r.fail(cat(where, ".", key), cat(seconds, " s: must be a whole number of propagation periods (",
                                           propagation, " s), at least ", least));
        return static_cast<int>(n);
      };
      p.onset_threshold = r.number_or(replay, where, "onset_N",
                                      p.onset_threshold * c.controller.force_scale_N, 0.0, 1e6, true) /
                          c.controller.force_scale_N;
      p.episode_steps = steps("episode_s", p.episode_steps, 2);
      p.warmup_steps = steps("warmup_s", p.warmup_steps, 0);
      if (p.warmup_steps >= p.episode_steps)
        r.fail(cat(where, ".warmup_s"), "must be shorter than episode_s");
      p.release_steps = steps("release_s", p.release_steps, 1);
      p.follow_steps = steps("follow_s", p.follow_steps, 0);
      if (p.follow_steps >= p.episode_steps - p.warmup_steps - p.release_steps)
        r.fail(cat(where, ".follow_s"), "must be shorter than episode_s less warmup_s and release_s");
      p.quiet_every = steps("quiet_every_s", p.quiet_every, 1);
      auto count = [&](const char* key, int fallback, int lo, int hi) {
        return replay.contains(key) ? static_cast<int>(r.integer(replay, where, key, lo, hi)) : fallback;
      };
      p.capacity = count("capacity", p.capacity, 1, 1000);
      p.holdout_capacity = count("holdout_capacity", p.holdout_capacity, 1, 1000);
      p.holdout_every = count("holdout_every", p.holdout_every, 2, 1000);
      p.batch = count("batch", p.batch, 1, 1000);
      p.steps_per_period = count("steps_per_period", p.steps_per_period, 1, 1000);
      p.eta = r.number_or(replay, where, "eta", p.eta, 0.0, 1e3, true);
      p.eta_min = r.number_or(replay, where, "eta_min", std::min(p.eta_min, p.eta), 0.0, p.eta, true);
      p.shrink = r.number_or(replay, where, "shrink", p.shrink, 0.0, 1.0, true);
      if (!(p.shrink < 1.0)) r.fail(cat(where, ".shrink"), cat(p.shrink, ": must be below 1"));
      p.grow = r.number_or(replay, where, "grow", p.grow, 1.0, 10.0);
      p.limit_fraction = r.number_or(replay, where, "limit_fraction", p.limit_fraction, 0.0, 10.0, true);
      p.limit_cost = r.number_or(replay, where, "limit_cost", p.limit_cost, 0.0, 1e9);
      p.online_step =
          replay.contains("online_step") ? r.boolean(replay, where, "online_step") : p.online_step;
      p.mirror = replay.contains("mirror") ? r.boolean(replay, where, "mirror") : p.mirror;
      p.acceptance = replay.contains("acceptance") ? r.boolean(replay, where, "acceptance") : p.acceptance;
      p.deadline_fraction =
          r.number_or(replay, where, "deadline_fraction", p.deadline_fraction, 0.0, 1.0, true);
      if (c.controller.error_mode != ErrorMode::kClosedLoop ||
          c.controller.force_input != ForceInput::kPushEstimate)
        r.fail(where, "needs error.mode \"closed_loop\" and network.force_input \"push_estimate\"");
      r.checked(where, [&] { p.validate(); });
      c.controller.replay = p;
    }
  }
  if (c.controller.retry_s > 0 && !c.controller.replay)
    r.fail("learning.guard.retry_s", "needs learning.replay: a held robot's pushes are what it learns from");
  c.controller = controller_config(c, c.controller.error_mode);
  c.reflex.period_s = propagation;
  if (root.contains("reflex")) {  // optional: the reflex reference's class
    const auto& reflex = r.object(root, "", "reflex");
    r.only_keys(reflex, "reflex",
                {"memory_s", "limit_fraction", "saturations_N", "impulse_levels_Ns", "impulse_window_s",
                 "admittances"});
    c.reflex.memory_s = r.number_or(reflex, "reflex", "memory_s", c.reflex.memory_s, propagation, 10.0);
    c.reflex.limit_fraction =
        r.number_or(reflex, "reflex", "limit_fraction", c.reflex.limit_fraction, 0.0, 1.0, true);
    c.reflex.impulse_window_s =
        r.number_or(reflex, "reflex", "impulse_window_s", c.reflex.impulse_window_s, propagation, 10.0);
    auto levels = [&](const char* key, std::vector<double>& out) {
      if (!reflex.contains(key)) return;
      const auto& list = reflex[key];
      if (!list.is_array() || list.size() > 16)
        r.fail(cat("reflex.", key), cat(list.dump(), ": expected a list of at most 16 levels"));
      out.clear();
      for (std::size_t i = 0; i < list.size(); ++i) {
        if (!list[i].is_number() || !(list[i].get<double>() > 0) || !std::isfinite(list[i].get<double>()))
          r.fail(cat("reflex.", key, "[", i, "]"), cat(list[i].dump(), ": must be a number > 0"));
        out.push_back(list[i].get<double>());
      }
    };
    levels("saturations_N", c.reflex.saturations_N);
    levels("impulse_levels_Ns", c.reflex.impulse_levels_Ns);
    if (reflex.contains("admittances")) {  // [[M kg, B N s/m, K N/m], ...]
      const auto& list = reflex["admittances"];
      if (!list.is_array() || list.size() > 64)
        r.fail("reflex.admittances", cat(list.dump(), ": expected a list of at most 64 [M, B, K] laws"));
      c.reflex.admittances.clear();
      for (std::size_t i = 0; i < list.size(); ++i) {
        const auto& law = list[i];
        const std::string where = cat("reflex.admittances[", i, "]");
        if (!law.is_array() || law.size() != 3 || !law[0].is_number() || !law[1].is_number() ||
            !law[2].is_number())
          r.fail(where, cat(law.dump(), ": expected [M kg, B N s/m, K N/m]"));
        const Admittance a{law[0].get<double>(), law[1].get<double>(), law[2].get<double>()};
        if (!(a.mass_kg > 0 && a.damping_Ns_per_m >= 0 && a.stiffness_N_per_m >= 0 &&
              std::isfinite(a.mass_kg) && std::isfinite(a.damping_Ns_per_m) &&
              std::isfinite(a.stiffness_N_per_m)))
          r.fail(where, cat(law.dump(), ": need M > 0, B >= 0, K >= 0"));
        c.reflex.admittances.push_back(a);
      }
    }
  }
  r.checked("", [&] { c.validate(); });
  return c;
}

}  // namespace robian
