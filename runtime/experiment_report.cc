// The experiment's report (docs/experiment.md, "The report"): report.json's fields from the
// figures run_experiment gathered.
#include <array>
#include <cmath>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "base/format.h"
#include "runtime/balance_controller.h"
#include "runtime/experiment_report.h"

namespace robian {
namespace {

nlohmann::json xyz(const std::array<double, 3>& v) { return {{"x", v[0]}, {"y", v[1]}, {"z", v[2]}}; }

// A finite number, or null (JSON has no infinity: a margin never measured, no support at all).
nlohmann::json finite_or_null(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

nlohmann::json balance_json(const BalanceFigures& b) {
  return {{"falls", b.falls},
          {"first_fall_s", b.first_fall_s < 0 ? nlohmann::json(nullptr) : nlohmann::json(b.first_fall_s)},
          {"min_margin_m", finite_or_null(b.min_margin_m)},
          {"lifted_s", b.lifted_s},
          {"sliding_s", b.sliding_s},
          {"fallen_s", b.fallen_s},
          {"fall_times_s", b.fall_times_s},
          {"fall_pushes", b.fall_pushes}};
}

nlohmann::json figures_json(const ForceFigures& f) {
  nlohmann::json j{{"rms_force_N", xyz(f.rms)}, {"peak_force_N", xyz(f.peak)}};
  if (f.balance) j["balance"] = balance_json(*f.balance);
  return j;
}

std::array<double, 3> reductions(const std::array<double, 3>& without, const std::array<double, 3>& with) {
  return {reduction_pct(without[0], with[0]), reduction_pct(without[1], with[1]),
          reduction_pct(without[2], with[2])};
}

// learned / reference, per axis; null where the reference removes less than 0.1 % (no
// ratio to speak of, e.g. an axis without pushes, or a reference worse than none: a ratio to a
// negative reduction would read backwards)
nlohmann::json fractions(const std::array<double, 3>& learned, const std::array<double, 3>& reference) {
  nlohmann::json j;
  const char* axes[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a)
    j[axes[a]] = reference[a] > 0.1 ? nlohmann::json(learned[a] / reference[a]) : nlohmann::json(nullptr);
  return j;
}

nlohmann::json mode_json(const ModeResult& m, const ForceFigures& none, const ForceFigures& reflex,
                         const ForceFigures& oracle, const std::optional<ForceFigures>& reflex_long,
                         const std::optional<ForceFigures>& onset_oracle) {
  const auto red = reductions(none.rms, m.steering.rms);
  nlohmann::json j;
  j["error_mode"] = to_string(m.mode);
  j["steering"] = figures_json(m.steering);
  j["reduction_rms_pct"] = xyz(red);
  j["reduction_peak_pct"] = xyz(reductions(none.peak, m.steering.peak));
  j["fraction_of_oracle_reduction"] = fractions(red, reductions(none.rms, oracle.rms));
  j["fraction_of_reflex_reduction"] = fractions(red, reductions(none.rms, reflex.rms));
  if (reflex_long)
    j["fraction_of_reflex_long_reduction"] = fractions(red, reductions(none.rms, reflex_long->rms));
  if (onset_oracle)
    j["fraction_of_onset_oracle_reduction"] = fractions(red, reductions(none.rms, onset_oracle->rms));
  j["learning"] = {{"iterations", m.iterations},
                   {"applied", m.applied},
                   {"rejected", m.rejected},
                   {"missing_parameters", m.missing},
                   {"history_gaps", m.history_gaps},
                   {"non_finite_outputs", m.non_finite},
                   {"link_lost_steps", m.link_lost_steps},
                   {"board_held_steps", m.board_held_steps},
                   {"fallen_steps", m.fallen_steps},
                   {"stand_ups", m.stand_ups},
                   {"guard",
                    {{"windows", m.guard_windows},
                     {"reverts", m.guard_reverts},
                     {"new_best", m.guard_new_best},
                     {"holds", m.guard_holds},
                     {"retries", m.guard_retries},
                     {"held_steps", m.guard_held_steps},
                     {"held_at_end", m.guard_held_at_end},
                     {"trip_windows", m.trip_windows},
                     {"trips", m.trips},
                     {"trip_max_ratio", m.trip_max_ratio},
                     {"steering_trip_windows", m.steering_trip_windows},
                     {"steering_trips", m.steering_trips},
                     {"steering_trip_max_ratio", m.steering_trip_max_ratio},
                     {"oscillation_probes", m.oscillation_probes},
                     {"oscillation_trips", m.oscillation_trips},
                     {"steering_oscillation_probes", m.steering_oscillation_probes},
                     {"steering_oscillation_trips", m.steering_oscillation_trips},
                     {"fall_trips", m.fall_trips},
                     {"steering_fall_trips", m.steering_fall_trips}}}};
  if (m.learning_balance) j["learning"]["balance"] = balance_json(*m.learning_balance);
  if (m.identified)
    j["learning"]["identification"] = {{"delay_s", m.identified->delay_s},
                                       {"steps", m.identified->steps},
                                       {"fit_rms_m", m.identified->fit_rms_m},
                                       {"zero_delay_rms_m", m.identified->zero_delay_rms_m},
                                       {"samples", m.identified->samples}};
  if (m.identified && m.identified->loop) {
    auto& id = j["learning"]["identification"];
    id["bandwidth_scale"] = m.identified->bandwidth_scale;
    id["mass_scale"] = m.identified->mass_scale;
    nlohmann::json base = nlohmann::json::array();
    for (const BaseMode& b : m.identified->base_mode)
      base.push_back({{"gain", b.gain}, {"frequency_hz", b.frequency_hz}, {"damping", b.damping}});
    id["base_mode"] = base;
    id["force_fit_rms_N"] = m.identified->force_fit_rms_N;
    id["file_force_rms_N"] = m.identified->file_force_rms_N;
  }
  if (m.replay) {
    const double held = m.replay_holdout_cost;
    j["learning"]["replay"] = {
        {"accepted", m.replay_accepted},
        {"rejected", m.replay_rejected},
        {"deadline_stops", m.replay_deadline_stops},
        {"rollouts", m.replay_rollouts},
        {"episodes_stored",
         {{"x", m.replay_stored[0]},
          {"y", m.replay_stored[1]},
          {"z", m.replay_stored[2]},
          {"quiet", m.replay_stored[3]}}},
        {"holdout_cost", std::isfinite(held) ? nlohmann::json(held) : nlohmann::json()},
        {"final_eta", m.replay_eta},
        {"last_batch_cost_of_none",
         std::isfinite(m.replay_batch_ratio) ? nlohmann::json(m.replay_batch_ratio) : nlohmann::json()}};
  }
  nlohmann::json curve = {{"t_s", m.curve_t}};
  curve["rms_force_N"] = {{"x", m.curve_rms[0]}, {"y", m.curve_rms[1]}, {"z", m.curve_rms[2]}};
  j["learning_curve"] = curve;
  return j;
}

nlohmann::json timing_json(const TimingSummary& t) {
  nlohmann::json j;
  for (int i = 0; i < static_cast<int>(Task::kCount); ++i) {
    const DurationStats& d = t.duration[i];
    j[std::string(to_string(static_cast<Task>(i)))] = {
        {"count", d.count()},      {"mean_us", 1e6 * d.mean()}, {"p99_us", 1e6 * d.percentile(0.99)},
        {"max_us", 1e6 * d.max()}, {"overruns", t.overruns[i]}, {"deadline_misses", t.deadline_misses[i]}};
  }
  return j;
}

}  // namespace

void record_gaps(const BalanceController& controller, ModeResult& result) {
  const auto& k = controller.counters();
  result.link_lost_steps += k.link_lost_steps, result.board_held_steps += k.board_held_steps;
  result.fallen_steps += k.fallen_steps, result.stand_ups += k.stand_ups;
}

void record_learning(const BalanceController& learner, bool replay, ModeResult& result) {
  record_gaps(learner, result);
  const auto& k = learner.counters();
  result.iterations = k.learning_iterations;
  result.applied = k.applied;
  result.rejected = k.rejected;
  result.missing = k.missing_parameters;
  result.history_gaps = k.history_gaps;
  result.guard_windows = k.guard_windows;
  result.guard_reverts = k.guard_reverts;
  result.guard_new_best = k.guard_new_best;
  result.guard_holds = k.guard_holds;
  result.guard_retries = k.guard_retries;
  result.guard_held_steps = k.guard_held_steps;
  result.guard_held_at_end = learner.guard_holding();
  result.trip_windows = k.trip_windows, result.trips = k.trips, result.trip_max_ratio = k.trip_max_ratio;
  result.oscillation_probes = k.oscillation_probes, result.oscillation_trips = k.oscillation_trips;
  result.fall_trips = k.fall_trips;
  result.non_finite = k.non_finite_outputs;
  result.replay = replay;
  result.replay_accepted = k.replay_accepted;
  result.replay_rejected = k.replay_rejected;
  result.replay_deadline_stops = k.replay_deadline_stops;
  result.replay_rollouts = k.replay_rollouts;
  for (int i = 0; i < 4; ++i) result.replay_stored[i] = k.replay_stored[i];
  result.replay_holdout_cost = k.replay_holdout_cost;
  result.replay_eta = k.replay_eta;
  result.replay_batch_ratio = k.replay_batch_ratio;
}

std::vector<std::string> reference_warnings(const ExperimentReport& r) {
  std::vector<std::string> out;
  if (!r.references) return out;
  const char* axes[3] = {"X", "Y", "Z"};
  // An axis whose no-control RMS is within 1.5 times the sensor noise has no pushes to speak of:
  // its percentages divide by noise.
  const double noise = r.config.torso.sensor.force_noise_N;
  for (int a = 0; a < 3; ++a)
    if (r.none.rms[a] < kNoiseFloorFactor * noise)
      out.push_back(cat(axes[a], ": no control's RMS force ", r.none.rms[a],
                        " N is at the sensor-noise floor (", kNoiseFloorFactor, " x ", noise,
                        " N): its percentages are not meaningful"));
  const std::pair<const char*, const ForceFigures*> refs[] = {
      {"reflex", &r.reflex},
      {"reflex_long", r.reflex_long ? &*r.reflex_long : nullptr},
      {"oracle", &r.oracle},
      {"onset oracle", r.onset_oracle ? &*r.onset_oracle : nullptr}};
  for (const auto& [name, f] : refs) {
    if (f == nullptr) continue;
    for (int a = 0; a < 3; ++a)
      if (r.none.rms[a] >= kNoiseFloorFactor * noise && f->rms[a] > r.none.rms[a])
        out.push_back(cat(name, " is worse than none on ", axes[a], " (",
                          reduction_pct(r.none.rms[a], f->rms[a]),
                          " %): fractions of its reduction are left out there"));
  }
  return out;
}

double reduction_pct(double without, double with) {
  return without > 0 ? 100.0 * (1.0 - with / without) : 0.0;
}

std::vector<SummaryRow> summary_rows(const nlohmann::json& j) {
  std::vector<SummaryRow> rows;
  if (!j.is_object() || !j.contains("baseline") || !j.at("baseline").is_object())
    return rows;  // no references
  auto add = [&](std::string name, const char* figures, const char* reduction) {
    if (!j.contains(figures) || !j.at(figures).is_object()) return;
    SummaryRow row{std::move(name), {}, std::nullopt, std::nullopt};
    const char* axes[3] = {"x", "y", "z"};
    for (int a = 0; a < 3; ++a) row.rms[a] = j.at(figures).at("rms_force_N").at(axes[a]).get<double>();
    if (const auto& f = j.at(figures); f.contains("balance")) {
      const auto& b = f.at("balance");
      BalanceFigures balance;
      balance.falls = b.at("falls").get<std::uint64_t>();
      balance.first_fall_s = b.at("first_fall_s").is_null() ? -1.0 : b.at("first_fall_s").get<double>();
      balance.min_margin_m = b.at("min_margin_m").is_null() ? -std::numeric_limits<double>::infinity()
                                                            : b.at("min_margin_m").get<double>();
      balance.lifted_s = b.at("lifted_s").get<double>();
      balance.sliding_s = b.at("sliding_s").get<double>();
      balance.fallen_s = b.at("fallen_s").get<double>();
      if (b.contains("fall_pushes")) {  // reports before they were kept have the count alone
        balance.fall_times_s = b.at("fall_times_s").get<std::vector<double>>();
        balance.fall_pushes = b.at("fall_pushes").get<std::vector<int>>();
      }
      row.balance = balance;
    }
    if (reduction) {
      std::array<double, 3> r{};
      for (int a = 0; a < 3; ++a) r[a] = j.at(reduction).at(axes[a]).get<double>();
      row.reduction_pct = r;
    }
    rows.push_back(std::move(row));
  };
  // at(): a report read from a file may lack a field (nlohmann::json::exception, never UB).
  const std::string mode = j.at("settings").at("error_mode").get<std::string>();
  add("none", "baseline", nullptr);
  add(cat("learned (", mode, j.contains("link") ? ", link)" : ")"), "steering", "reduction_rms_pct");
  add(j.at("reflex").at("certified").get<bool>() ? "reflex" : "reflex (NOT certified)", "reflex",
      "reflex_reduction_rms_pct");
  add("reflex_long", "reflex_long", "reflex_long_reduction_rms_pct");
  add("onset oracle", "onset_oracle", "onset_oracle_reduction_rms_pct");
  add(j.at("oracle").at("certified").get<bool>() ? "oracle" : "oracle (NOT certified)", "oracle",
      "oracle_reduction_rms_pct");
  return rows;
}

nlohmann::json ExperimentReport::to_json() const {
  nlohmann::json j;
  j["format"] = "robian-report";
  j["version"] = 1;
  j["config"] = config.source.empty() ? std::string()
                                      : std::filesystem::absolute(config.source).lexically_normal().string();
  j["experiment"] = config.document;  // what ran, the overrides applied: it runs again unchanged
  j["seed"] = config.seed;
  j["scheduler"] = realtime ? "realtime" : "lockstep";
  j["steer_only"] = steer_only;
  const ControllerSettings& k = config.controller;
  j["settings"] = {{"topology", {k.spec.topology.inputs, k.spec.topology.hidden, k.spec.topology.outputs}},
                   {"activation", to_string(k.spec.activation)},
                   {"eta", k.learner.eta},
                   {"window", k.learner.window},
                   {"max_window", k.max_window},
                   {"error_mode", to_string(primary.mode)},
                   {"error_gain", k.error_gain},
                   {"force_scale_N", k.force_scale_N},
                   {"propagation_period_s", config.schedule.propagation_period_s()},
                   {"learning_period_s", config.schedule.learning_period_s()},
                   {"sensor_period_s", config.schedule.sensor_period_s},
                   {"stand_s", config.stand_s},
                   {"learn_s", config.learn_s},
                   {"steer_s", config.steer_s}};
  const auto oracle_red = reductions(none.rms, oracle.rms);
  const nlohmann::json m = mode_json(primary, none, reflex, oracle, reflex_long, onset_oracle);
  j["steering"] = m["steering"];
  j["baseline"] = figures_json(none);
  j["reflex"] = figures_json(reflex);
  j["reflex"]["certified"] = reflex_design.certified();
  j["reflex"]["memory_s"] = reflex_design.options.memory_s;
  j["reflex"]["limit_fraction"] = reflex_design.options.limit_fraction;
  {
    nlohmann::json cert;
    const char* axes[3] = {"x", "y", "z"};
    for (int a = 0; a < 3; ++a) {
      const ReflexCertificate& rc = reflex_design.certificate[a];
      cert[axes[a]] = {{"certified", rc.certified()},
                       {"cost_N2s", rc.cost},
                       {"lower_bound_N2s", rc.lower_bound},
                       {"none_cost_N2s", rc.none_cost},
                       {"primal_residual", rc.primal_residual},
                       {"rows", rc.rows},
                       {"rounds", rc.rounds},
                       {"solver_iterations", rc.iterations},
                       {"solver_status", rc.status}};
    }
    j["reflex"]["certificate"] = cert;
  }
  j["reflex_reduction_rms_pct"] = xyz(reductions(none.rms, reflex.rms));
  j["reflex_reduction_peak_pct"] = xyz(reductions(none.peak, reflex.peak));
  j["fraction_of_reflex_reduction"] = m["fraction_of_reflex_reduction"];
  j["oracle"] = figures_json(oracle);
  j["oracle"]["certified"] = oracle_certified;
  j["reduction_rms_pct"] = m["reduction_rms_pct"];
  j["reduction_peak_pct"] = m["reduction_peak_pct"];
  j["oracle_reduction_rms_pct"] = xyz(oracle_red);
  j["oracle_reduction_peak_pct"] = xyz(reductions(none.peak, oracle.peak));
  j["fraction_of_oracle_reduction"] = m["fraction_of_oracle_reduction"];
  for (const auto& [name, figures] :
       {std::pair{"reflex_long", &reflex_long}, std::pair{"onset_oracle", &onset_oracle}})
    if (*figures) {
      j[name] = figures_json(**figures);
      j[cat(name, "_reduction_rms_pct")] = xyz(reductions(none.rms, (*figures)->rms));
      j[cat("fraction_of_", name, "_reduction")] = m[cat("fraction_of_", name, "_reduction")];
    }
  j["reference_warnings"] = reference_warnings(*this);
  j["learning"] = m["learning"];
  j["learning_curve"] = m["learning_curve"];
  if (reference_curves) {  // none, the reflex and the oracle on the same windows of the learning stage
    const ReferenceCurves& rc = *reference_curves;
    auto axes = [](const std::array<std::vector<double>, 3>& v) {
      return nlohmann::json{{"x", v[0]}, {"y", v[1]}, {"z", v[2]}};
    };
    j["learning_curve"]["references"] = {
        {"t_s", rc.t}, {"none", axes(rc.none)}, {"reflex", axes(rc.reflex)}, {"oracle", axes(rc.oracle)}};
  }
  j["rejected_steps"] = primary.rejected;
  j["modes"] = nlohmann::json::object();
  j["modes"][std::string(to_string(primary.mode))] = m;
  if (compared)
    j["modes"][std::string(to_string(compared->mode))] =
        mode_json(*compared, none, reflex, oracle, reflex_long, onset_oracle);
  j["timing"] = timing_json(primary.timing);
  const DurationStats& late = primary.timing.propagation_lateness;
  j["propagation_start_lateness_us"] = {
      {"p50", 1e6 * late.percentile(0.5)}, {"p99", 1e6 * late.percentile(0.99)}, {"max", 1e6 * late.max()}};
  j["deadline_misses"] = primary.timing.total_deadline_misses();
  std::uint64_t overruns = 0;
  for (auto o : primary.timing.overruns) overruns += o;
  j["overruns"] = overruns;
  j["lost_telemetry"] = primary.lost_telemetry;
  j["speed"] = {{"simulated_s", simulated_s},
                {"wall_s", wall_s},
                {"times_realtime", wall_s > 0 ? simulated_s / wall_s : 0.0},
                {"total_wall_s", total_wall_s}};
  j["warnings"] = primary.warnings;
  if (primary.link) {
    nlohmann::json counters = nlohmann::json::object();
    for (const auto& [name, value] : primary.link->counters) counters[name] = value;
    j["link"] = {{"state", primary.link->state},
                 {"board_state", primary.link->board_state},
                 {"rtt_s", primary.link->rtt_s},
                 {"pushes", primary.link->experiment_pushes ? "the experiment's" : "the board's"},
                 {"counters", counters}};
  }
  if (!references) {  // over the link (the pushes were the board's) or --no-references
    j["references"] = primary.link ? "not run: the pushes were the board's" : "not run: asked not to";
    for (const char* key :
         {"baseline", "reflex", "oracle", "reduction_rms_pct", "reduction_peak_pct",
          "reflex_reduction_rms_pct", "reflex_reduction_peak_pct", "fraction_of_reflex_reduction",
          "oracle_reduction_rms_pct", "oracle_reduction_peak_pct", "fraction_of_oracle_reduction",
          "reflex_long", "reflex_long_reduction_rms_pct", "fraction_of_reflex_long_reduction", "onset_oracle",
          "onset_oracle_reduction_rms_pct", "fraction_of_onset_oracle_reduction", "reference_warnings"})
      j[key] = nullptr;
    j["modes"] = nlohmann::json::object();
  }
  return j;
}

}  // namespace robian
