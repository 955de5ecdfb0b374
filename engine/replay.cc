#include "engine/replay.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "base/format.h"

namespace robian {

void ReplaySettings::validate() const {
  auto positive_int = [](const char* field, int v, int most) {
    if (v < 1 || v > most)
      throw std::invalid_argument(cat("learning.replay.", field, ": ", v, ": must be in [1, ", most, "]"));
  };
  if (!(onset_threshold > 0) || !std::isfinite(onset_threshold))
    throw std::invalid_argument(cat("learning.replay.onset_threshold: ", onset_threshold, ": must be > 0"));
  if (warmup_steps < 0 || warmup_steps >= episode_steps)
    throw std::invalid_argument(cat("learning.replay.warmup_steps: ", warmup_steps,
                                    ": must be in [0, episode_steps = ", episode_steps, ")"));
  positive_int("episode_steps", episode_steps, 5000);
  positive_int("release_steps", release_steps, 100000);
  // A whole episode holds its warm-up, a push with its release and the follow-through: with a
  // longer follow-through, none could end.
  if (follow_steps < 0 || follow_steps >= episode_steps - warmup_steps - release_steps)
    throw std::invalid_argument(cat("learning.replay.follow_steps: ", follow_steps,
                                    ": must be in [0, episode_steps - warmup_steps - release_steps = ",
                                    episode_steps - warmup_steps - release_steps, ")"));
  positive_int("quiet_every", quiet_every, 10000000);
  positive_int("capacity", capacity, 1000);
  positive_int("holdout_capacity", holdout_capacity, 1000);
  if (holdout_every < 2 || holdout_every > 1000)
    throw std::invalid_argument(
        cat("learning.replay.holdout_every: ", holdout_every, ": must be in [2, 1000]"));
  positive_int("batch", batch, 1000);
  positive_int("steps_per_period", steps_per_period, 1000);
  if (!(eta > 0) || !std::isfinite(eta))
    throw std::invalid_argument(cat("learning.replay.eta: ", eta, ": must be > 0"));
  if (!(eta_min > 0) || !(eta_min <= eta))
    throw std::invalid_argument(
        cat("learning.replay.eta_min: ", eta_min, ": must be in ]0, eta = ", eta, "]"));
  if (!(shrink > 0 && shrink < 1))
    throw std::invalid_argument(cat("learning.replay.shrink: ", shrink, ": must be in ]0, 1["));
  if (!(grow >= 1) || !std::isfinite(grow))
    throw std::invalid_argument(cat("learning.replay.grow: ", grow, ": must be >= 1"));
  if (!(beta1 >= 0 && beta1 < 1) || !(beta2 >= 0 && beta2 < 1))
    throw std::invalid_argument(
        cat("learning.replay.beta1, beta2: ", beta1, ", ", beta2, ": must be in [0, 1["));
  if (!(limit_fraction > 0) || !std::isfinite(limit_fraction))
    throw std::invalid_argument(cat("learning.replay.limit_fraction: ", limit_fraction, ": must be > 0"));
  if (!(limit_cost >= 0) || !std::isfinite(limit_cost))
    throw std::invalid_argument(cat("learning.replay.limit_cost: ", limit_cost, ": must be >= 0"));
  if (!(deadline_fraction > 0 && deadline_fraction <= 1))
    throw std::invalid_argument(
        cat("learning.replay.deadline_fraction: ", deadline_fraction, ": must be in ]0, 1]"));
}

// ---- EpisodeStore ----------------------------------------------------------------------------

EpisodeStore::EpisodeStore(const ReplaySettings& s, int lags)
    : warmup_(s.warmup_steps),
      credited_(s.episode_steps),
      length_(s.episode_steps + lags),
      release_(s.release_steps),
      follow_(s.follow_steps),
      quiet_every_(s.quiet_every),
      capacity_(s.capacity),
      holdout_capacity_(s.holdout_capacity),
      holdout_every_(s.acceptance ? s.holdout_every : 0),
      threshold_(s.onset_threshold) {
  s.validate();
  if (lags < 1) throw std::invalid_argument(cat("replay: the loop model's lags ", lags, ": must be >= 1"));
  recent_.setZero(3, length_);
  restart();
  int first = 0;
  for (int p = 0; p < 8; ++p) {
    first_[p] = first;
    first += slot_count(p);
  }
  data_.setZero(3, static_cast<Eigen::Index>(first) * length_);
}

void EpisodeStore::restart() {
  t_ = 0;
  pending_ = {-1, -1, -1};
  open_ = -1;
  onsets_ = 0;
  active_ = {};
  below_ = {};
  last_activity_ = last_quiet_ = 0;
}

void EpisodeStore::clear() {
  restart();
  count_ = {};
  next_ = {};
  stored_ = {};
  ++holdout_version_;
}

void EpisodeStore::observe(const std::array<double, 3>& d) {
  const int ring = static_cast<int>(recent_.cols());
  for (int a = 0; a < 3; ++a) recent_(a, t_ % ring) = d[a];
  if (follow_ > 0) {
    observe_whole(d);
    return;
  }
  bool pending_any = false;
  for (int a = 0; a < 3; ++a) {
    const double magnitude = std::abs(d[a]);
    if (!active_[a]) {
      if (magnitude > threshold_) {  // an onset
        active_[a] = true;
        below_[a] = 0;
        if (pending_[a] < 0 && t_ >= warmup_) pending_[a] = t_ - warmup_;
      }
    } else if (magnitude < 0.5 * threshold_) {
      if (++below_[a] >= release_) active_[a] = false;
    } else {
      below_[a] = 0;
    }
    if (active_[a]) last_activity_ = t_;
    if (pending_[a] >= 0 && t_ == pending_[a] + length_ - 1) {
      keep(a, pending_[a]);
      pending_[a] = -1;
    }
    pending_any = pending_any || pending_[a] >= 0;
  }
  // Quiet: a whole episode's stretch (and its warm-up) with no axis active.
  if (!pending_any && t_ - last_activity_ >= length_ + warmup_ && t_ - last_quiet_ >= quiet_every_ &&
      t_ + 1 >= length_) {
    keep(kQuiet, t_ - length_ + 1);
    last_quiet_ = t_;
  }
  ++t_;
}

void EpisodeStore::observe_whole(const std::array<double, 3>& d) {
  const std::int64_t activity_before = last_activity_;
  bool onset = false;
  int onset_axis = 0;
  for (int a = 0; a < 3; ++a) {
    const double magnitude = std::abs(d[a]);
    if (!active_[a]) {
      if (magnitude > threshold_) {
        if (!onset) onset_axis = a;
        onset = true;
        active_[a] = true;
        below_[a] = 0;
      }
    } else if (magnitude < 0.5 * threshold_) {
      if (++below_[a] >= release_) active_[a] = false;
    } else {
      below_[a] = 0;
    }
    if (active_[a]) last_activity_ = t_;
  }
  // Whether the activity before this step was above half the threshold no later than `from`
  // (an axis stays active for release_ steps below it): a stretch from there on holds none of it.
  const auto clear_from = [&](std::int64_t from) { return activity_before - release_ < from; };
  if (onset && open_ >= 0) {
    if (onsets_ < kMaxOnsets) {
      onset_at_[onsets_] = t_ - warmup_;
      activity_before_[onsets_++] = activity_before;
    }
  } else if (onset && t_ >= warmup_ && clear_from(t_ - warmup_)) {
    // (Not while another push, left out of the last episode, is still under way: its tail
    // would be in this one's warm-up.)
    open_ = t_ - warmup_;
    open_class_ = onset_axis;
    onsets_ = 0;
  }
  if (open_ >= 0) {
    const bool quiet = std::none_of(active_.begin(), active_.end(), [](bool a) { return a; });
    if (quiet && t_ - last_activity_ >= follow_) {
      keep(open_class_, open_, t_ + 1);  // every push of it whole, and its follow-through
      open_ = -1;
    } else if (t_ - open_ + 1 >= credited_) {
      // A push still under way at the longest episode: end the episode before the latest onset
      // whose earlier activity had ended before it and had its follow-through inside the episode
      // (none: drop it).
      for (int i = onsets_ - 1; i >= 0; --i)
        if (activity_before_[i] - release_ < onset_at_[i] &&
            activity_before_[i] + follow_ < open_ + credited_) {
          keep(open_class_, open_, onset_at_[i]);
          break;
        }
      open_ = -1;
    }
  }
  // Quiet episodes as in the fixed mode.
  if (open_ < 0 && t_ - last_activity_ >= length_ + warmup_ && t_ - last_quiet_ >= quiet_every_ &&
      t_ + 1 >= length_) {
    keep(kQuiet, t_ - length_ + 1);
    last_quiet_ = t_;
  }
  ++t_;
}

void EpisodeStore::keep(int cls, std::int64_t start, std::int64_t end) {
  const bool holdout = holdout_every_ > 0 && stored_[cls] % static_cast<std::uint64_t>(holdout_every_) ==
                                                 static_cast<std::uint64_t>(holdout_every_ - 1);
  const int p = part(cls, holdout);
  const int ring = static_cast<int>(recent_.cols());
  const Eigen::Index base = static_cast<Eigen::Index>(first_[p] + next_[p]) * length_;
  for (int s = 0; s < length_; ++s) {
    if (end >= 0 && start + s >= end)
      data_.col(base + s).setZero();
    else
      data_.col(base + s) = recent_.col((start + s) % ring);
  }
  next_[p] = (next_[p] + 1) % slot_count(p);
  count_[p] = std::min(count_[p] + 1, slot_count(p));
  ++stored_[cls];
  if (holdout) ++holdout_version_;
}

Eigen::Map<const Eigen::MatrixXd> EpisodeStore::episode(int cls, bool holdout, int i) const {
  const int p = part(cls, holdout);
  return {data_.data() + static_cast<Eigen::Index>(first_[p] + i) * length_ * 3, 3, length_};
}

// ---- ReplayLearner ---------------------------------------------------------------------------

namespace {

LearnerSettings engine_settings(const LearnerSettings& learner, const ReplaySettings& replay) {
  LearnerSettings s = learner;
  s.window = replay.episode_steps;  // every credited step of the episode in the window
  s.clip_norm = 0.0;
  s.eta_decay_updates = 0.0;
  return s;
}

}  // namespace

ReplayLearner::ReplayLearner(const NetworkSpec& spec, const LoopModel& model, const ReplaySettings& settings,
                             const LearnerSettings& learner, const Parameters& initial)
    : spec_(spec),
      settings_((settings.validate(), settings)),
      learner_settings_(learner),
      model_(model),
      store_(settings, model.lags),
      gradient_engine_(spec, initial, engine_settings(learner, settings), settings.episode_steps, 2),
      history_(spec, settings.episode_steps + model.lags),
      state_(spec),
      eta_(settings.eta) {
  if (spec.topology.inputs < spec.topology.outputs || spec.topology.outputs != 3)
    throw std::invalid_argument("replay: the network needs 3 outputs and a force input per output");
  gradient_engine_.set_loop_model(model_);  // validates the model
  const int k = spec.topology.inputs, m = spec.topology.outputs, lags = model_.lags;
  inputs_.setZero(k);
  signals_.setZero(m);
  outputs_.setZero(lags + store_.length(), m);
  Eigen::MatrixXd stacked(k + m, m * lags);
  stacked.topRows(k) = model_.response;
  stacked.bottomRows(m) = model_.signal_response;
  for (int r = 0; r < k + m; ++r)
    for (int j = 0; j < m; ++j)
      if (stacked.block(r, j * lags, 1, lags).cwiseAbs().maxCoeff() > 0.0) blocks_.push_back({r, j});
  reversed_.setZero(lags, static_cast<Eigen::Index>(blocks_.size()));
  for (std::size_t b = 0; b < blocks_.size(); ++b)
    for (int l = 0; l < lags; ++l)
      reversed_(lags - 1 - l, static_cast<Eigen::Index>(b)) =
          stacked(blocks_[b][0], blocks_[b][1] * lags + l);
  gradient_ = Parameters(spec.size());
  candidate_ = Parameters(spec.size());
  kept_ = initial;
  const Eigen::Index size = initial.flat().size();
  normalized_.resize(size);
}

double ReplayLearner::rollout(const Parameters& p, const Eigen::Ref<const Eigen::MatrixXd>& episode,
                              double sign, bool record, Eigen::MatrixXd* trace) {
  const int k = spec_.topology.inputs, m = spec_.topology.outputs, lags = model_.lags;
  const int n = spec_.size(), first_out = n - m;
  const int length = store_.length(), credited = settings_.episode_steps;
  const std::uint64_t version = gradient_engine_.version();
  // The network and the plant start at rest, from zero: an episode then also charges the
  // network's walk to its own rest, which keeps that rest near neutral. (Starting from the rest
  // instead, held fixed in the gradient, let it drift: seeds 1-4 fell to 0.43 and 0.11 of the
  // reflex on X and Z, and Y to -40 %.)
  state_.reset();
  outputs_.setZero();
  double cost = 0.0;
  for (int t = 0; t < length; ++t) {
    // The plant in imagination: the pushes, and the model's response to the outputs before t.
    inputs_.setZero();
    inputs_.head(m) = sign * episode.col(t);
    signals_ = sign * episode.col(t);
    for (std::size_t b = 0; b < blocks_.size(); ++b) {
      const auto [r, j] = blocks_[b];
      // sum_l response_l y_j(t - 1 - l): rows t .. t + lags - 1 hold y_j(t - lags) .. y_j(t - 1).
      const double acc = reversed_.col(static_cast<Eigen::Index>(b)).dot(outputs_.col(j).segment(t, lags));
      if (r < k)
        inputs_[r] += acc;
      else
        signals_[r - k] += acc;
    }
    if (trace) trace->col(t) = inputs_;
    // The loop model's cost of the step (engine/loop_model.h), as the learner's loss counts it.
    double step_cost = 0.0;
    for (int i = 0; i < k; ++i) {
      step_cost += 0.5 * model_.input_cost[i] * inputs_[i] * inputs_[i];
      if (model_.has_limits()) step_cost += model_.limit_penalty(i, inputs_[i]);
    }
    for (int j = 0; j < m; ++j) step_cost += 0.5 * model_.signal_cost[j] * signals_[j] * signals_[j];
    cost += spec_.dt * step_cost;

    if (t < credited && silent_) {
      outputs_.row(lags + t).setZero();  // no control: nothing to propagate
    } else if (t < credited) {
      propagate(spec_, p, inputs_, state_);  // eq. 6-8
      for (int j = 0; j < m; ++j) outputs_(lags + t, j) = state_.y[first_out + j];
      if (record) history_.push(state_.y_prev, state_.f, signals_, version);
    } else {
      // After the credited steps the outputs no longer reach the model (the targets return to
      // neutral). The network's state carries no cost there, so the stored step holds only
      // what the cost reads.
      if (record) {
        state_.y_prev.setZero();
        state_.y_prev.head(k) = inputs_;
        state_.f.setZero();
        history_.push(state_.y_prev, state_.f, signals_, version);
      }
    }
  }
  return cost;
}

double ReplayLearner::episode_cost(const Parameters& p, const Eigen::Ref<const Eigen::MatrixXd>& episode) {
  double cost = rollout(p, episode, 1.0, false);
  if (settings_.mirror) cost += rollout(p, episode, -1.0, false);
  return cost;
}

double ReplayLearner::imagine(const Parameters& p, const Eigen::Ref<const Eigen::MatrixXd>& episode,
                              Eigen::MatrixXd& inputs) {
  inputs.resize(spec_.topology.inputs, store_.length());
  return rollout(p, episode, 1.0, false, &inputs);
}

double ReplayLearner::add_episode_gradient(const Parameters& p,
                                           const Eigen::Ref<const Eigen::MatrixXd>& episode,
                                           Parameters& gradient) {
  double cost = episode_gradient(p, episode, 1.0, gradient);
  if (settings_.mirror) cost += episode_gradient(p, episode, -1.0, gradient);
  return cost;
}

double ReplayLearner::episode_gradient(const Parameters& p, const Eigen::Ref<const Eigen::MatrixXd>& episode,
                                       double sign, Parameters& gradient) {
  gradient_engine_.reset_parameters(p);
  history_.clear();
  rollout(p, episode, sign, true);
  if (!gradient_engine_.photograph(history_)) return 0.0;  // cannot happen: the history is whole
  if (gradient_engine_.backpropagate_costs() != LearnOutcome::kApplied) return 0.0;
  gradient_engine_.compute_gradient();
  gradient.flat() += gradient_engine_.gradient().flat();
  return gradient_engine_.loss();
}

double ReplayLearner::holdout_cost(const Parameters& p) {
  double cost = 0.0;
  for (int c = 0; c < settings_.classes(); ++c)
    for (int i = 0; i < store_.count(c, true); ++i) {
      cost += episode_cost(p, store_.episode(c, true, i));
      replayed_ += static_cast<std::uint64_t>(signs());
    }
  return cost;
}

ReplayOutcome ReplayLearner::step(const Parameters& p, Parameters& out) {
  int training = 0, held = 0;
  for (int c = 0; c < settings_.classes(); ++c) {
    training += store_.count(c, false);
    held += store_.count(c, true);
  }
  if (training == 0 || (settings_.acceptance && held == 0)) return ReplayOutcome::kIdle;
  // The acceptance test compares with the held-out cost of the set we start from, on the
  // held-out episodes as they are now.
  if (settings_.acceptance &&
      (!holdout_valid_ || holdout_version_ != store_.holdout_version() || !(p.flat() == kept_.flat()))) {
    holdout_cost_ = holdout_cost(p);
    holdout_version_ = store_.holdout_version();
    kept_.flat() = p.flat();
    holdout_valid_ = true;
  }

  // The minibatch: one class after the other, each class's episodes in turn.
  gradient_.flat().setZero();
  batch_cost_ = batch_none_cost_ = 0.0;
  for (int b = 0; b < settings_.batch; ++b) {
    int c = next_class_;
    while (store_.count(c, false) == 0) c = (c + 1) % settings_.classes();
    next_class_ = (c + 1) % settings_.classes();
    const int i = cursor_[c]++ % store_.count(c, false);
    batch_cost_ += add_episode_gradient(p, store_.episode(c, false, i), gradient_);
    silent_ = true;  // the same episode with no control, for the ratio shown
    batch_none_cost_ += episode_cost(p, store_.episode(c, false, i));
    silent_ = false;
    replayed_ += static_cast<std::uint64_t>(signs());
  }

  // The normalised step (Adam), on the kinds being learnt.
  const LearnerSettings& ls = learner_settings_;
  if (!ls.learn_weights) gradient_.weights().setZero();
  if (!ls.learn_bias) gradient_.bias().setZero();
  if (!ls.learn_tau) gradient_.tau().setZero();
  const auto reject = [&] {
    ++rejected_;
    eta_ = std::max(eta_ * settings_.shrink, settings_.eta_min);
    return ReplayOutcome::kRejected;
  };
  if (!gradient_.flat().allFinite()) return reject();
  normalized_.apply(p.flat(), gradient_.flat(), eta_, settings_.beta1, settings_.beta2, candidate_.flat());
  const int d = spec_.topology.driven();
  candidate_.tau().tail(d) =
      candidate_.tau().tail(d).cwiseMax(std::max(spec_.dt, ls.tau_min)).cwiseMin(ls.tau_max);
  if (!candidate_.flat().allFinite()) return reject();

  if (settings_.acceptance) {
    const double held_cost = holdout_cost(candidate_);
    if (!(held_cost <= holdout_cost_)) return reject();
    holdout_cost_ = held_cost;
  }
  out.flat() = candidate_.flat();
  kept_.flat() = candidate_.flat();
  eta_ = std::min(eta_ * settings_.grow, settings_.eta);
  ++accepted_;
  return ReplayOutcome::kAccepted;
}

}  // namespace robian
