// Learning in imagination (docs/engine.md, "Replay"): the closed-loop mode's stored pushes
// replayed through the loop model with the *current* network.
//
// The push estimate (the network's force inputs in the closed-loop mode) barely depends on the
// controller's outputs, so a recorded push can be run again as if it happened now. Each episode
// is a stretch of the estimate d(t) (network units, three axes); its imagined closed-loop
// rollout starts the network from rest and closes the loop through the model's FIR
// (engine/loop_model.h):
//   c_k(t) = d_k(t) + sum_{j,l} signal_response(k, j lags + l) y_j(t - 1 - l)   (the forces)
//   u_i(t) = d_i(t) [force inputs] + sum_{j,l} response(i, j lags + l) y_j(t - 1 - l)
// for its `episode_steps` credited steps; after them the outputs are no longer fed to the model
// (the targets return to neutral) and the model's `lags` more steps let every credited output's
// consequences die out. The episode's cost is the loop model's (eq. 9 in its closed-loop form,
// with the stroke penalty), summed over all its steps, and its gradient is what the existing
// TdbpttLearner computes on that imagined trajectory with every credited step in its window:
// full-episode BPTT, exact for the imagined cost (tests/engine/replay_test.cc checks it against
// central finite differences).
//
// One replay step: the summed gradient of a minibatch of training episodes that cycles over the
// classes (push episodes per axis, quiet ones), a normalised step (Adam), and an acceptance
// test: the step is taken only if the imagined cost of the held-out episodes does not rise;
// otherwise it is dropped and the step shrinks.
//
// Everything is sized at construction; observe(), step() and the costs allocate nothing and
// never throw (tests/engine/allocation_test.cc). Not thread-safe: the learning task owns it.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include "engine/ctrnn.h"
#include "engine/history.h"
#include "engine/loop_model.h"
#include "engine/tdbptt.h"

namespace robian {

struct ReplaySettings {
  // Episodes. A push episode opens when an axis's |d| crosses onset_threshold (network units:
  // force / force_scale) and ends its credited part episode_steps after its start, warmup_steps
  // before the onset; an axis's next onset needs |d| below half the threshold for release_steps,
  // and opens an episode only if the axis has none open.
  double onset_threshold = 0.3;
  int warmup_steps = 20;
  int episode_steps = 100;
  int release_steps = 10;
  // 0: every push episode is cut episode_steps after its start, whatever is under way then.
  // Otherwise an episode ends once every axis has been quiet for follow_steps, so that it holds
  // each of its pushes whole with the network's answer to it; a push that could not end with its
  // follow-through inside episode_steps is left out (the episode is zero from its warm-up on),
  // and the rest of the episode is quiet (zero). Cutting at a fixed length ended a joined push half-way: the
  // network was charged for answering it (its targets sent back to neutral mid-push), and the network's
  // behaviour after the cut was never charged (docs/experiment.md, "Replay").
  int follow_steps = 0;
  // A quiet episode (no onset in it) is kept every quiet_every steps of quiet.
  int quiet_every = 500;
  // The store: per class (X, Y, Z pushes and quiet) `capacity` training episodes and
  // `holdout_capacity` held-out ones; every holdout_every-th episode of a class is held out.
  // Full parts overwrite their oldest episode.
  int capacity = 16;
  int holdout_capacity = 3;
  int holdout_every = 4;
  // Work: `batch` training episodes per replay step, `steps_per_period` replay steps per
  // learning period (in real time at most that many, until the deadline).
  int batch = 4;
  int steps_per_period = 1;
  // The normalised step: eta at first and at most, times shrink after a rejected step (down to
  // eta_min), times grow after an accepted one.
  double eta = 0.003, eta_min = 1e-5, shrink = 0.5, grow = 1.05;
  double beta1 = 0.9, beta2 = 0.999;
  // The stroke in imagination: an encoder input beyond limit_fraction of its stroke costs
  // limit_cost / 2 times the excess squared (0: no penalty).
  double limit_fraction = 0.85, limit_cost = 100.0;
  // Replay every episode also with its pushes reversed (-d): the loop is linear and people push
  // both ways, and without it a minibatch whose pushes happen to share a sign teaches the network
  // an offset that the next push the other way pays for (measured: the minibatch's gradient at
  // -0.96 cosine with the held-out one on seed 2's first steps, every step rejected).
  bool mirror = true;
  // The acceptance test: a step is taken only if the held-out episodes' imagined cost does not
  // rise. Off: every finite step is taken and nothing is held out. Measured on seeds 1-4 of
  // improved.json with fixed 1-s episodes (docs/experiment.md, "Replay"): with 1-8 held-out episodes per
  // class the test rejected 60-95 % of the steps, because single pushes of different lengths ask for opposite
  // changes, and the learner stalled (X 0.41, Z 0.04 of the reflex in the median, against 0.74 and 0.68 with
  // it off).
  bool acceptance = false;
  // Keep the on-line TDBPTT step as well (false: replay instead of it).
  bool online_step = false;
  // Real time: replay stops before this fraction of the learning period has passed.
  double deadline_fraction = 0.5;

  // Throws std::invalid_argument naming the field.
  void validate() const;
  int classes() const { return 4; }
};

// The stored episodes: a ring of recent push estimates, the onset detector and, per class and
// part, a ring of whole episodes. Allocation-free after construction.
class EpisodeStore {
 public:
  static constexpr int kQuiet = 3;  // class index of quiet episodes (0-2 are the axes)

  EpisodeStore(const ReplaySettings& settings, int lags);

  // One measured step's push estimate, per axis (network units).
  void observe(const std::array<double, 3>& d);
  // The measured sequence broke (a lost step, a reset): pending episodes are dropped.
  void restart();
  void clear();

  int length() const { return length_; }  // steps per stored episode (credited + lags)
  int count(int cls, bool holdout) const { return count_[part(cls, holdout)]; }
  // Episode i (0 .. count - 1) of a class and part: 3 x length(), column t the step.
  Eigen::Map<const Eigen::MatrixXd> episode(int cls, bool holdout, int i) const;
  std::uint64_t stored(int cls) const { return stored_[cls]; }  // ever stored, per class
  // Changes whenever the held-out part changes (an acceptance test must then start again).
  std::uint64_t holdout_version() const { return holdout_version_; }

 private:
  int part(int cls, bool holdout) const { return 2 * cls + (holdout ? 1 : 0); }
  void observe_whole(const std::array<double, 3>& d);  // follow_steps > 0
  // Stores the ring's steps from `start`, those from `end` on (if before the episode's end) as zeros.
  void keep(int cls, std::int64_t start, std::int64_t end = -1);
  int slot_count(int p) const { return p % 2 ? holdout_capacity_ : capacity_; }

  int warmup_, credited_, length_, release_, follow_, quiet_every_, capacity_, holdout_capacity_,
      holdout_every_;
  double threshold_;
  Eigen::MatrixXd recent_;  // 3 x ring of the newest estimates
  std::int64_t t_ = 0;      // steps observed since the last restart
  // The start of each axis's open episode (-1: none). A push on an axis whose episode is open
  // joins it: letting it open one of its own (up to four at once) stored a third more, mostly
  // overlapping, episodes and cost Y its reduction on two seeds of 11-20 (-0.1 and 0.9 %).
  std::array<std::int64_t, 3> pending_{-1, -1, -1};
  // follow_steps > 0: the one open episode (its start, -1: none), its class, and for each later
  // onset inside it where it began (its warm-up before the crossing) and when the activity
  // before it last was: where the episode may end if that push cannot.
  static constexpr int kMaxOnsets = 32;
  std::int64_t open_ = -1;
  int open_class_ = 0, onsets_ = 0;
  std::array<std::int64_t, kMaxOnsets> onset_at_{}, activity_before_{};
  std::array<bool, 3> active_{};  // the axis's |d| is above half the threshold
  std::array<int, 3> below_{};    // steps the axis has been back below it
  std::int64_t last_activity_ = 0, last_quiet_ = 0;
  Eigen::MatrixXd data_;  // 3 x (length per slot), every part's slots one after the other
  std::array<int, 8> first_{}, count_{}, next_{};
  std::array<std::uint64_t, 4> stored_{};
  std::uint64_t holdout_version_ = 0;
};

enum class ReplayOutcome {
  kAccepted,  // the held-out cost did not rise: the step was taken
  kRejected,  // it rose (or the step was not finite): dropped, the step shrank
  kIdle,      // no training or no held-out episode yet
};

class ReplayLearner {
 public:
  // `model` is the closed-loop mode's (the stroke penalty is added here); `learner` gives the
  // kinds learnt and the time constants' bounds. Throws std::invalid_argument on bad settings.
  ReplayLearner(const NetworkSpec& spec, const LoopModel& model, const ReplaySettings& settings,
                const LearnerSettings& learner, const Parameters& initial);

  const ReplaySettings& settings() const { return settings_; }
  const LoopModel& model() const { return model_; }
  EpisodeStore& store() { return store_; }
  const EpisodeStore& store() const { return store_; }

  // The imagined cost of one episode (3 x store().length()) under p (with mirror, of the episode
  // and its reverse).
  double episode_cost(const Parameters& p, const Eigen::Ref<const Eigen::MatrixXd>& episode);
  // Its gradient, added to `gradient`; returns the cost (equal to episode_cost's).
  double add_episode_gradient(const Parameters& p, const Eigen::Ref<const Eigen::MatrixXd>& episode,
                              Parameters& gradient);
  // The same, with the imagined inputs of every step (inputs x length; resized, so it may allocate).
  double imagine(const Parameters& p, const Eigen::Ref<const Eigen::MatrixXd>& episode,
                 Eigen::MatrixXd& inputs);
  // The imagined cost of every held-out episode under p.
  double holdout_cost(const Parameters& p);

  // One replay step from p. kAccepted: `out` holds the new set.
  ReplayOutcome step(const Parameters& p, Parameters& out);

  double eta() const { return eta_; }
  // Of the set the last step kept (NaN without the acceptance test).
  double last_holdout_cost() const {
    return settings_.acceptance ? holdout_cost_ : std::numeric_limits<double>::quiet_NaN();
  }
  double last_batch_cost() const { return batch_cost_; }
  // The last minibatch's imagined cost over its cost with no control (the outputs held at zero):
  // below 1, replay expects the network to do better than none on those episodes.
  double last_batch_ratio() const {
    return batch_none_cost_ > 0 ? batch_cost_ / batch_none_cost_ : std::numeric_limits<double>::quiet_NaN();
  }
  std::uint64_t accepted() const { return accepted_; }
  std::uint64_t rejected() const { return rejected_; }
  std::uint64_t episodes_replayed() const { return replayed_; }

 private:
  // The rollout; pushes every step into history_ when `record`.
  double rollout(const Parameters& p, const Eigen::Ref<const Eigen::MatrixXd>& episode, double sign,
                 bool record, Eigen::MatrixXd* inputs = nullptr);
  double episode_gradient(const Parameters& p, const Eigen::Ref<const Eigen::MatrixXd>& episode, double sign,
                          Parameters& gradient);
  int signs() const { return settings_.mirror ? 2 : 1; }

  NetworkSpec spec_;
  ReplaySettings settings_;
  LearnerSettings learner_settings_;
  LoopModel model_;
  EpisodeStore store_;
  TdbpttLearner gradient_engine_;  // the existing learner, on the imagined trajectories
  History history_;
  PropagationState state_;
  Eigen::VectorXd inputs_, signals_;
  // The rollout's outputs, one column per output, after `lags` zeros: y_j(t) in row lags + t.
  Eigen::MatrixXd outputs_;
  // The non-zero (row, output) blocks of the stacked responses (rows 0..inputs-1 the inputs,
  // then the signals), each a column of `reversed_` with its lags in reverse order, so that a
  // step's response is one contiguous dot product with the outputs before it.
  std::vector<std::array<int, 2>> blocks_;
  Eigen::MatrixXd reversed_;  // lags x blocks

  Parameters gradient_, candidate_, kept_;
  NormalizedStep normalized_;
  double eta_;
  double holdout_cost_ = 0.0, batch_cost_ = 0.0, batch_none_cost_ = 0.0;
  bool holdout_valid_ = false;
  bool silent_ = false;  // no control: the outputs held at zero (last_batch_ratio's denominator)
  std::uint64_t holdout_version_ = 0;
  std::array<int, 4> cursor_{};
  int next_class_ = 0;
  std::uint64_t accepted_ = 0, rejected_ = 0, replayed_ = 0;
};

}  // namespace robian
