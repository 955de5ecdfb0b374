// The setup panel's "More settings": every key of the experiment file the panel's main fields do
// not hold, one editor each, built from one table (key path, label, kind, range, and the value a
// config has there, in the file's units), so that a key and its editor cannot part.
#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QSpinBox>

#include "app/workbench/setup_panel.h"
#include "engine/replay.h"

namespace robian {
namespace {

enum class Kind { kNumber, kInteger, kBool, kList, kText };
enum class Applies { kAlways, kReplay, kLoopModel };

struct Key {
  const char* key;
  const char* label;
  Kind kind;
  double lo = 0, hi = 0;
  int decimals = 3;
  const char* suffix = "";
  Applies applies = Applies::kAlways;
  std::function<nlohmann::json(const ExperimentConfig&)> value;
};

ReplaySettings replay_of(const ExperimentConfig& c) { return c.controller.replay.value_or(ReplaySettings{}); }
double period(const ExperimentConfig& c) { return c.schedule.propagation_period_s(); }
// A replay length in steps, in the file's seconds.
std::function<nlohmann::json(const ExperimentConfig&)> replay_seconds(int ReplaySettings::*steps) {
  return [steps](const ExperimentConfig& c) { return nlohmann::json(replay_of(c).*steps * period(c)); };
}
template <typename T>
std::function<nlohmann::json(const ExperimentConfig&)> replay_field(T ReplaySettings::*field) {
  return [field](const ExperimentConfig& c) { return nlohmann::json(replay_of(c).*field); };
}

std::vector<Key> more_keys() {
  using J = nlohmann::json;
  using C = const ExperimentConfig&;
  const Applies R = Applies::kReplay, M = Applies::kLoopModel;
  return {
      {"plant", "plant file (a torso or a biped)", Kind::kText, 0, 0, 0, "", Applies::kAlways,
       [](C c) { return J(c.document.value("plant", std::string())); }},
      {"stages.steer_quiet_s", "steering: quiet first", Kind::kNumber, 0, 1e5, 2, " s", Applies::kAlways,
       [](C c) { return J(c.steer_quiet_s); }},
      {"network.init.bias", "initial biases [from, to]", Kind::kList, 0, 0, 0, "", Applies::kAlways,
       [](C c) {
         return J{c.init.bias_min, c.init.bias_max};
       }},
      {"learning.tau_min_s", "learning: T_j at least", Kind::kNumber, 0, 1e9, 4, " s", Applies::kAlways,
       [](C c) { return J(c.controller.learner.tau_min); }},
      {"learning.tau_max_s", "learning: T_j at most", Kind::kNumber, 0.001, 1e9, 3, " s", Applies::kAlways,
       [](C c) { return J(c.controller.learner.tau_max); }},
      {"error.model.mass_scale", "loop model: mass x", Kind::kNumber, 0.1, 10, 3, "", M,
       [](C c) { return J(c.model_mass_scale); }},
      {"error.model.bandwidth_scale", "loop model: bandwidth x", Kind::kNumber, 0.1, 10, 3, "", M,
       [](C c) { return J(c.model_bandwidth_scale); }},
      {"error.model.delay_s", "loop model: command delay", Kind::kNumber, 0, 1, 4, " s", M,
       [](C c) { return J(c.model_delay_s.value_or(c.torso.command_delay_s)); }},
      {"learning.guard.oscillation_s", "oscillation watch: active for (0: off)", Kind::kNumber, 0, 1e6, 2,
       " s", Applies::kAlways, [](C c) { return J(c.controller.oscillation_s); }},
      {"learning.guard.oscillation_N", "oscillation watch: change above", Kind::kNumber, 0.001, 1e6, 3, " N",
       Applies::kAlways, [](C c) { return J(c.controller.oscillation_N); }},
      {"learning.guard.retry_s", "guard: retry after a hold (0: never)", Kind::kNumber, 0, 1e6, 2, " s", R,
       [](C c) { return J(c.controller.retry_s); }},
      {"learning.replay.onset_N", "replay: onset", Kind::kNumber, 0.001, 1e6, 2, " N", R,
       [](C c) { return J(replay_of(c).onset_threshold * c.controller.force_scale_N); }},
      {"learning.replay.warmup_s", "replay: warm-up", Kind::kNumber, 0, 1e5, 3, " s", R,
       replay_seconds(&ReplaySettings::warmup_steps)},
      {"learning.replay.episode_s", "replay: episode", Kind::kNumber, 0, 1e5, 3, " s", R,
       replay_seconds(&ReplaySettings::episode_steps)},
      {"learning.replay.release_s", "replay: release", Kind::kNumber, 0, 1e5, 3, " s", R,
       replay_seconds(&ReplaySettings::release_steps)},
      {"learning.replay.follow_s", "replay: follow-through", Kind::kNumber, 0, 1e5, 3, " s", R,
       replay_seconds(&ReplaySettings::follow_steps)},
      {"learning.replay.quiet_every_s", "replay: a quiet episode every", Kind::kNumber, 0, 1e5, 3, " s", R,
       replay_seconds(&ReplaySettings::quiet_every)},
      {"learning.replay.capacity", "replay: episodes per class", Kind::kInteger, 1, 1000, 0, "", R,
       replay_field(&ReplaySettings::capacity)},
      {"learning.replay.holdout_capacity", "replay: held out per class", Kind::kInteger, 1, 1000, 0, "", R,
       replay_field(&ReplaySettings::holdout_capacity)},
      {"learning.replay.holdout_every", "replay: hold out every", Kind::kInteger, 2, 1000, 0, "", R,
       replay_field(&ReplaySettings::holdout_every)},
      {"learning.replay.batch", "replay: minibatch", Kind::kInteger, 1, 1000, 0, "", R,
       replay_field(&ReplaySettings::batch)},
      {"learning.replay.steps_per_period", "replay: steps per period", Kind::kInteger, 1, 1000, 0, "", R,
       replay_field(&ReplaySettings::steps_per_period)},
      {"learning.replay.eta", "replay: eta", Kind::kNumber, 1e-9, 1e3, 6, "", R,
       replay_field(&ReplaySettings::eta)},
      {"learning.replay.eta_min", "replay: eta at least", Kind::kNumber, 1e-12, 1e3, 8, "", R,
       replay_field(&ReplaySettings::eta_min)},
      {"learning.replay.shrink", "replay: eta x after a rejection", Kind::kNumber, 0.001, 0.999, 3, "", R,
       replay_field(&ReplaySettings::shrink)},
      {"learning.replay.grow", "replay: eta x after an acceptance", Kind::kNumber, 1, 10, 3, "", R,
       replay_field(&ReplaySettings::grow)},
      {"learning.replay.limit_fraction", "replay: stroke penalty beyond", Kind::kNumber, 0.001, 10, 3, "", R,
       replay_field(&ReplaySettings::limit_fraction)},
      {"learning.replay.limit_cost", "replay: stroke penalty", Kind::kNumber, 0, 1e9, 1, "", R,
       replay_field(&ReplaySettings::limit_cost)},
      {"learning.replay.deadline_fraction", "replay: real-time deadline", Kind::kNumber, 0.001, 1, 3, "", R,
       replay_field(&ReplaySettings::deadline_fraction)},
      {"learning.replay.online_step", "replay: keep the on-line step", Kind::kBool, 0, 0, 0, "", R,
       replay_field(&ReplaySettings::online_step)},
      {"learning.replay.mirror", "replay: mirrored pushes too", Kind::kBool, 0, 0, 0, "", R,
       replay_field(&ReplaySettings::mirror)},
      {"learning.replay.acceptance", "replay: held-out acceptance test", Kind::kBool, 0, 0, 0, "", R,
       replay_field(&ReplaySettings::acceptance)},
      {"reflex.memory_s", "reflex: memory", Kind::kNumber, 0.001, 10, 3, " s", Applies::kAlways,
       [](C c) { return J(c.reflex.memory_s); }},
      {"reflex.limit_fraction", "reflex: within this of the limits", Kind::kNumber, 0.001, 1, 3, "",
       Applies::kAlways, [](C c) { return J(c.reflex.limit_fraction); }},
      {"reflex.impulse_window_s", "reflex: impulse window", Kind::kNumber, 0.001, 10, 3, " s",
       Applies::kAlways, [](C c) { return J(c.reflex.impulse_window_s); }},
      {"reflex.saturations_N", "reflex: saturations (N)", Kind::kList, 0, 0, 0, "", Applies::kAlways,
       [](C c) { return J(c.reflex.saturations_N); }},
      {"reflex.impulse_levels_Ns", "reflex: impulse levels (N s)", Kind::kList, 0, 0, 0, "", Applies::kAlways,
       [](C c) { return J(c.reflex.impulse_levels_Ns); }},
      {"reflex.admittances", "reflex: admittances [[M, B, K], ...]", Kind::kList, 0, 0, 0, "",
       Applies::kAlways,
       [](C c) {
         J laws = J::array();
         for (const Admittance& a : c.reflex.admittances)
           laws.push_back({a.mass_kg, a.damping_Ns_per_m, a.stiffness_N_per_m});
         return laws;
       }},
  };
}

}  // namespace

void SetupPanel::buildMoreSettings(QWidget* box) {
  Editors& e = editors_;
  auto* form = new QFormLayout(box);
  form->setContentsMargins(0, 0, 0, 0);
  // The compared mode: none, or another mode run beside the primary one (error.compare_with).
  auto* compare = new QComboBox;
  compare->addItems({"none", "paper", "sensitivity", "closed_loop"});
  compare->setToolTip("error.compare_with: another error mode run after the primary one, for the report");
  form->addRow("compare with", compare);
  e.byKey["error.compare_with"] = compare;
  bind("error.compare_with", [compare] {
    return compare->currentText() == "none" ? nlohmann::json(nullptr)
                                            : nlohmann::json(compare->currentText().toStdString());
  });
  fields_.back().editor = compare;
  fields_.back().show = [compare](const ExperimentConfig& c) {
    compare->setCurrentText(c.compare_mode ? QString::fromUtf8(to_string(*c.compare_mode).data()) : "none");
  };
  // What the learner learns (learning.learn: all three, or none of the key).
  auto* weights = new QCheckBox("weights");
  auto* bias = new QCheckBox("biases");
  auto* tau = new QCheckBox("T_j");
  auto* kinds = new QHBoxLayout;
  for (QCheckBox* b : {weights, bias, tau}) kinds->addWidget(b);
  auto* kindsBox = new QWidget;
  kindsBox->setLayout(kinds);
  kinds->setContentsMargins(0, 0, 0, 0);
  kindsBox->setToolTip("learning.learn: which parameters the gradient changes (§3.2 learns all three)");
  form->addRow("learning: learns", kindsBox);
  e.byKey["learning.learn"] = kindsBox;
  bind("learning.learn", [weights, bias, tau] {
    return nlohmann::json{
        {"weights", weights->isChecked()}, {"bias", bias->isChecked()}, {"tau", tau->isChecked()}};
  });
  fields_.back().editor = kindsBox;
  fields_.back().show = [weights, bias, tau](const ExperimentConfig& c) {
    weights->setChecked(c.controller.learner.learn_weights);
    bias->setChecked(c.controller.learner.learn_bias);
    tau->setChecked(c.controller.learner.learn_tau);
  };

  for (const Key& k : more_keys()) {
    QWidget* editor = nullptr;
    std::function<nlohmann::json()> read;
    std::function<void(const nlohmann::json&)> set;
    switch (k.kind) {
      case Kind::kNumber: {
        auto* b = new QDoubleSpinBox;
        b->setDecimals(k.decimals);
        b->setRange(k.lo, k.hi);
        b->setSuffix(k.suffix);
        read = [b] { return nlohmann::json(b->value()); };
        set = [b](const nlohmann::json& v) { b->setValue(v.get<double>()); };
        editor = b;
        break;
      }
      case Kind::kInteger: {
        auto* b = new QSpinBox;
        b->setRange(static_cast<int>(k.lo), static_cast<int>(k.hi));
        read = [b] { return nlohmann::json(b->value()); };
        set = [b](const nlohmann::json& v) { b->setValue(v.get<int>()); };
        editor = b;
        break;
      }
      case Kind::kBool: {
        auto* b = new QCheckBox;
        read = [b] { return nlohmann::json(b->isChecked()); };
        set = [b](const nlohmann::json& v) { b->setChecked(v.get<bool>()); };
        editor = b;
        break;
      }
      case Kind::kText: {
        auto* l = new QLineEdit;
        read = [l] { return nlohmann::json(l->text().toStdString()); };
        set = [l](const nlohmann::json& v) { l->setText(QString::fromStdString(v.get<std::string>())); };
        editor = l;
        break;
      }
      case Kind::kList: {
        // JSON as the file writes it; text that is not JSON goes to the file's reader as it is,
        // which names the key and says what it expects.
        auto* l = new QLineEdit;
        read = [l] {
          const std::string text = l->text().toStdString();
          nlohmann::json v = nlohmann::json::parse(text, nullptr, false);
          return v.is_discarded() ? nlohmann::json(text) : v;
        };
        set = [l](const nlohmann::json& v) { l->setText(QString::fromStdString(v.dump())); };
        editor = l;
        break;
      }
    }
    editor->setToolTip(QString("%1 (docs/experiment.md)").arg(k.key));
    form->addRow(k.label, editor);
    e.byKey[k.key] = editor;
    bind(k.key, read);
    fields_.back().editor = editor;
    fields_.back().show = [set, value = k.value](const ExperimentConfig& c) { set(value(c)); };
    editor->setProperty("applies", static_cast<int>(k.applies));
  }
}

void SetupPanel::greyMore(bool replay, bool loop_model) {
  for (const auto& [key, editor] : editors_.byKey) {
    const auto applies = static_cast<Applies>(editor->property("applies").toInt());
    editor->setEnabled(applies == Applies::kReplay      ? replay
                       : applies == Applies::kLoopModel ? loop_model
                                                        : true);
  }
}

}  // namespace robian
