// Reading and checking an experiment file (docs/experiment.md, "Configuration"), and the
// controller settings an experiment implies: one place for the CLI, the workbench and the tests.
#include <cmath>
#include <stdexcept>
#include <string>

#include "base/format.h"
#include "base/json_config.h"
#include "runtime/controller_parts.h"
#include "runtime/experiment_config.h"
#include "runtime/experiment_keys.h"
#include "runtime/references.h"

namespace robian {

ControllerConfig controller_config(const ExperimentConfig& c, ErrorMode mode) {
  ControllerConfig k{c.controller};
  k.error_mode = mode;
  if (mode != ErrorMode::kClosedLoop) {
    k.replay.reset();  // replay imagines through the closed-loop model
    k.retry_s = 0.0;   // and a retry's set is what replay learnt while held
  }
  k.spec.dt = c.schedule.propagation_period_s();
  k.weight_N = c.torso.total_mass() * c.torso.gravity;
  for (int a = 0; a < 3; ++a) k.stroke_m[a] = c.torso.actuator[a].stroke_m;
  k.model_torso = experiment_torso(c);
  for (int a = 0; a < 3; ++a) {
    k.model_torso.mass[a] *= c.model_mass_scale;
    k.model_torso.actuator[a].bandwidth_hz *= c.model_bandwidth_scale;
  }
  if (c.model_delay_s) k.model_torso.command_delay_s = *c.model_delay_s;
  return k;
}

void ExperimentConfig::validate() const {
  torso.validate();
  pushes.validate();
  if (steer_pushes) steer_pushes->validate();
  controller_config(*this, controller.error_mode).validate();
  init.validate(schedule.propagation_period_s());
  schedule.validate();
  auto positive = [](const char* what, double v) {
    if (!(v > 0) || !std::isfinite(v)) throw std::invalid_argument(cat(what, ": ", v, ": must be > 0"));
  };
  if (!(stand_s >= 0) || !std::isfinite(stand_s))
    throw std::invalid_argument(cat("stages.stand_s: ", stand_s, ": must be >= 0"));
  // Identification excites the plant for all but the stand's last second (experiment.cc,
  // stand_stage); a live session identifies when it is made, so this is refused with the file.
  if ((identify_loop || identify_delay) && stand_s < 2.0)
    throw std::invalid_argument(
        cat(identify_loop ? "error.model.identify_loop" : "error.model.identify_delay",
            ": needs a stand stage of at least 2 s (stages.stand_s is ", stand_s, " s)"));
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

namespace {

// The reader's view of the key table (experiment_keys.h): a key's range, and what its absence
// means, are the table's, and so are the keys an object may hold.
class Keys {
 public:
  explicit Keys(const ConfigReader& r) : r_(r) {}
  void set_period(double s) { period_ = s; }

  void only(const nlohmann::json& object, std::string_view path) const {
    const std::vector<std::string_view> children = experiment_key_children(path);
    r_.only_keys(object, std::string(path), children);
  }
  const nlohmann::json& object(const nlohmann::json& parent, std::string_view path) const {
    const ExperimentKey& k = key(path);
    return r_.object(parent, std::string(k.parent()), std::string(k.leaf()).c_str());
  }
  double number(const nlohmann::json& parent, std::string_view path) const {
    const ExperimentKey& k = key(path);
    return r_.number(parent, std::string(k.parent()), std::string(k.leaf()).c_str(), k.lower(period_), k.hi,
                     k.open_lo);
  }
  double number_or(const nlohmann::json& parent, std::string_view path, double fallback) const {
    const ExperimentKey& k = key(path);
    return r_.number_or(parent, std::string(k.parent()), std::string(k.leaf()).c_str(), fallback,
                        k.lower(period_), k.hi, k.open_lo);
  }
  std::int64_t integer(const nlohmann::json& parent, std::string_view path) const {
    const ExperimentKey& k = key(path);
    return r_.integer(parent, std::string(k.parent()), std::string(k.leaf()).c_str(),
                      static_cast<std::int64_t>(k.lo), static_cast<std::int64_t>(k.hi));
  }
  std::array<double, 2> range(const nlohmann::json& parent, std::string_view path) const {
    const ExperimentKey& k = key(path);
    return r_.range(parent, std::string(k.parent()), std::string(k.leaf()).c_str(), k.lo, k.hi);
  }
  std::array<double, 3> vector3(const nlohmann::json& parent, std::string_view path) const {
    const ExperimentKey& k = key(path);
    return r_.vector3(parent, std::string(k.parent()), std::string(k.leaf()).c_str(), k.lo, k.hi);
  }
  // Every plain key: the file's value, or its field's default when it (or its object) is absent.
  void read_plain(const nlohmann::json& root, ExperimentConfig& c) const {
    for (const ExperimentKey& k : experiment_keys()) {
      if (!k.plain) continue;
      const nlohmann::json* parent = &root;
      for (std::string_view rest = k.parent(); parent && !rest.empty();) {
        const auto dot = rest.find('.');
        const std::string name(rest.substr(0, dot));
        parent = parent->is_object() && parent->contains(name) ? &(*parent)[name] : nullptr;
        rest = dot == std::string_view::npos ? std::string_view() : rest.substr(dot + 1);
      }
      k.plain(c) = parent ? number_or(*parent, k.path, k.plain_default()) : k.plain_default();
    }
  }

 private:
  static const ExperimentKey& key(std::string_view path) {
    const ExperimentKey* k = find_experiment_key(path);
    if (!k) throw std::logic_error(cat("the experiment key table has no ", path));
    return *k;
  }

  const ConfigReader& r_;
  double period_ = 0.0;  // the propagation period, once read
};

}  // namespace

ExperimentConfig parse_experiment(const nlohmann::json& root, const std::filesystem::path& path) {
  const ConfigReader r(path.filename());
  Keys keys(r);
  r.header(root, "robian-experiment", 1);
  keys.only(root, "");
  ExperimentConfig c;
  c.source = path;
  c.seed = static_cast<std::uint64_t>(keys.integer(root, "seed"));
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

  const auto& stages = keys.object(root, "stages");
  keys.only(stages, "stages");
  c.stand_s = keys.number(stages, "stages.stand_s");
  c.learn_s = keys.number(stages, "stages.learn_s");
  c.steer_s = keys.number(stages, "stages.steer_s");
  c.steer_quiet_s = keys.number_or(stages, "stages.steer_quiet_s", 1.0);
  if (c.steer_quiet_s >= c.steer_s)
    r.fail("stages.steer_quiet_s", cat(c.steer_quiet_s, ": must be below steer_s"));

  // Periods must be whole multiples: the sensor runs at the plant's step, P at a multiple of
  // it, learning at a multiple of P.
  const auto& periods = keys.object(root, "periods");
  keys.only(periods, "periods");
  const double sensor = c.torso.step_s;
  const double propagation = keys.number(periods, "periods.propagation_s");
  const double learning = keys.number(periods, "periods.learning_s");
  keys.set_period(propagation);
  auto multiple = [&](const char* field, double value, double of, const char* of_name) {
    const double ratio = value / of;
    if (std::abs(ratio - std::round(ratio)) > 1e-9 * std::max(1.0, ratio) || std::round(ratio) < 1)
      r.fail(cat("periods.", field), cat(value, ": not a whole multiple of the ", of_name, " (", of, " s)"));
    return static_cast<int>(std::lround(ratio));
  };
  c.schedule.sensor_period_s = sensor;
  c.schedule.sensor_per_propagation = multiple("propagation_s", propagation, sensor, "sensor period");
  c.schedule.propagation_per_learning = multiple("learning_s", learning, propagation, "propagation period");

  const auto& network = keys.object(root, "network");
  keys.only(network, "network");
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
  const auto& init = keys.object(network, "network.init");
  keys.only(init, "network.init");
  if (init.contains("rule")) {
    c.init.rule = r.checked("network.init.rule",
                            [&] { return parse_init_rule(r.string(init, "network.init", "rule")); });
  }
  if (c.init.rule == InitRule::kTable3) {
    const auto w = keys.range(init, "network.init.weights");
    c.init.weight_min = w[0];
    c.init.weight_max = w[1];
  } else {
    c.init.gain = keys.number(init, "network.init.gain");
  }
  const auto b = keys.range(init, "network.init.bias");
  c.init.bias_min = b[0];
  c.init.bias_max = b[1];
  c.init.tau_max = keys.number(init, "network.init.tau_max_s");

  const auto& learning_json = keys.object(root, "learning");
  keys.only(learning_json, "learning");
  LearnerSettings& s = c.controller.learner;
  s.eta = keys.number(learning_json, "learning.eta");
  c.controller.max_window = static_cast<int>(keys.integer(learning_json, "learning.max_window"));
  s.window = static_cast<int>(keys.integer(learning_json, "learning.window"));
  if (s.window > c.controller.max_window)
    r.fail("learning.window",
           cat(s.window, ": larger than the history (max_window = ", c.controller.max_window, ")"));
  s.eta_decay_updates = keys.number_or(learning_json, "learning.eta_decay_s", 0.0) / learning;
  if (learning_json.contains("guard")) {
    const auto& guard = keys.object(learning_json, "learning.guard");
    keys.only(guard, "learning.guard");
    // A window is 0 (off) or at least one propagation period.
    const auto window = [&](const char* key, const char* off) {
      const std::string at = cat("learning.guard.", key);
      const double w = keys.number_or(guard, at, 0.0);
      if (w > 0 && w < propagation)
        r.checked(at, [&] {
          throw std::invalid_argument(
              cat(w, " s: shorter than the propagation period (", propagation, " s); 0 turns ", off, " off"));
        });
      return w;
    };
    c.controller.guard_window_s = window("window_s", "the guard's windows");
    c.controller.trip_window_s = window("trip_window_s", "the trip");
    c.controller.oscillation_s = keys.number_or(guard, "learning.guard.oscillation_s", 0.0);
    if (c.controller.oscillation_s > 0 && c.controller.oscillation_s < OscillationWatch::kSlice_s)
      r.fail("learning.guard.oscillation_s", cat(c.controller.oscillation_s, " s: at least one slice of ",
                                                 OscillationWatch::kSlice_s, " s; 0 turns the watch off"));
    c.controller.retry_s = window("retry_s", "the retries");
    if (guard.contains("fall_trip")) c.controller.fall_trip = r.boolean(guard, "learning.guard", "fall_trip");
  }
  c.controller.average_updates = keys.number_or(learning_json, "learning.average_s", 0.0) / learning;
  if (learning_json.contains("step_rule")) {
    s.step_rule = r.checked("learning.step_rule", [&] {
      return parse_step_rule(r.string(learning_json, "learning", "step_rule"));
    });
  }
  s.tau_max = keys.number_or(learning_json, "learning.tau_max_s", 1e4);
  if (learning_json.contains("learn")) {
    const auto& learn = keys.object(learning_json, "learning.learn");
    keys.only(learn, "learning.learn");
    s.learn_weights = r.boolean(learn, "learning.learn", "weights");
    s.learn_bias = r.boolean(learn, "learning.learn", "bias");
    s.learn_tau = r.boolean(learn, "learning.learn", "tau");
  }

  const auto& error = keys.object(root, "error");
  keys.only(error, "error");
  if (error.contains("model")) {  // the loop model's error, for studies: it scales the torso file's
    const auto& model = keys.object(error, "error.model");
    keys.only(model, "error.model");
    if (model.contains("identify_delay"))
      c.identify_delay = r.boolean(model, "error.model", "identify_delay");
    if (model.contains("identify_loop")) c.identify_loop = r.boolean(model, "error.model", "identify_loop");
    if (model.contains("delay_s")) {
      c.model_delay_s = keys.number(model, "error.model.delay_s");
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
  c.controller.error_gain = keys.vector3(error, "error.gain");
  c.controller.force_scale_N = keys.number(error, "error.force_scale_N");
  if (learning_json.contains("replay")) {
    // Learning in imagination (engine/replay.h): times in seconds, the onset in newtons.
    const auto& replay = keys.object(learning_json, "learning.replay");
    const std::string where = "learning.replay";
    keys.only(replay, where);
    if (!replay.contains("enabled") || r.boolean(replay, where, "enabled")) {
      ReplaySettings p;
      auto steps = [&](const char* key, int fallback, int least) {
        const std::string at = cat(where, ".", key);
        const double seconds = keys.number_or(replay, at, fallback * propagation);
        const long n = std::lround(seconds / propagation);
        if (n < least ||
            std::abs(static_cast<double>(n) * propagation - seconds) > 1e-9 * std::max(1.0, seconds))
          r.fail(at, cat(seconds, " s: must be a whole number of propagation periods (", propagation,
                         " s), at least ", least));
        return static_cast<int>(n);
      };
      p.onset_threshold =
          keys.number_or(replay, "learning.replay.onset_N", p.onset_threshold * c.controller.force_scale_N) /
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
      auto count = [&](const char* key, int fallback) {
        const std::string at = cat(where, ".", key);
        return replay.contains(key) ? static_cast<int>(keys.integer(replay, at)) : fallback;
      };
      p.capacity = count("capacity", p.capacity);
      p.holdout_capacity = count("holdout_capacity", p.holdout_capacity);
      p.holdout_every = count("holdout_every", p.holdout_every);
      p.batch = count("batch", p.batch);
      p.steps_per_period = count("steps_per_period", p.steps_per_period);
      p.eta = keys.number_or(replay, "learning.replay.eta", p.eta);
      p.eta_min = keys.number_or(replay, "learning.replay.eta_min", std::min(p.eta_min, p.eta));
      if (p.eta_min > p.eta)
        r.fail(cat(where, ".eta_min"), cat(p.eta_min, ": must be at most eta (", p.eta, ")"));
      p.shrink = keys.number_or(replay, "learning.replay.shrink", p.shrink);
      if (!(p.shrink < 1.0)) r.fail(cat(where, ".shrink"), cat(p.shrink, ": must be below 1"));
      p.grow = keys.number_or(replay, "learning.replay.grow", p.grow);
      p.limit_fraction = keys.number_or(replay, "learning.replay.limit_fraction", p.limit_fraction);
      p.limit_cost = keys.number_or(replay, "learning.replay.limit_cost", p.limit_cost);
      p.online_step =
          replay.contains("online_step") ? r.boolean(replay, where, "online_step") : p.online_step;
      p.mirror = replay.contains("mirror") ? r.boolean(replay, where, "mirror") : p.mirror;
      p.acceptance = replay.contains("acceptance") ? r.boolean(replay, where, "acceptance") : p.acceptance;
      p.deadline_fraction = keys.number_or(replay, "learning.replay.deadline_fraction", p.deadline_fraction);
      if (c.controller.error_mode != ErrorMode::kClosedLoop ||
          c.controller.force_input != ForceInput::kPushEstimate)
        r.fail(where, "needs error.mode \"closed_loop\" and network.force_input \"push_estimate\"");
      r.checked(where, [&] { p.validate(); });
      c.controller.replay = p;
    }
  }
  if (c.controller.retry_s > 0 && !c.controller.replay)
    r.fail("learning.guard.retry_s", "needs learning.replay: a held robot's pushes are what it learns from");
  c.reflex.period_s = propagation;
  if (root.contains("reflex")) {  // optional: the reflex reference's class
    const auto& reflex = keys.object(root, "reflex");
    keys.only(reflex, "reflex");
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
  keys.read_plain(root, c);  // the plain numbers: from the table alone
  r.checked("", [&] { c.validate(); });
  return c;
}

}  // namespace robian
