#include "app/workbench/setup_panel.h"

#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFileDialog>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QSpinBox>
#include <algorithm>
#include <cmath>

#include "runtime/experiment_keys.h"

namespace robian {
namespace {

// An editor for the experiment file's number at `key`: its range, unit and precision are the key
// table's (runtime/experiment_keys.h), the reader's own. An open lower end is the first value
// above it the field can show; a range that starts at the propagation period starts at the
// field's least step (the reader refuses what is shorter, naming the key).
QDoubleSpinBox* number(std::string_view key) {
  const ExperimentKey* k = find_experiment_key(key);
  if (!k) qFatal("setup panel: %.*s is not a key of the experiment file", int(key.size()), key.data());
  auto* b = new QDoubleSpinBox;
  b->setDecimals(k->decimals);
  const double step = std::pow(10.0, -k->decimals);
  b->setRange(k->open_lo || k->lo_is_period ? std::max(k->lo, 0.0) + step : k->lo, k->hi);
  if (!k->unit.empty()) b->setSuffix(QString(" %1").arg(QString::fromUtf8(k->unit.data(), k->unit.size())));
  b->setToolTip(QString("%1: %2").arg(QString::fromUtf8(key.data(), key.size()),
                                      QString::fromUtf8(k->label.data(), k->label.size())));
  return b;
}

QComboBox* choice(const QStringList& items) {
  auto* c = new QComboBox;
  c->addItems(items);
  return c;
}

QHBoxLayout* row(std::initializer_list<QWidget*> widgets) {
  auto* h = new QHBoxLayout;
  for (QWidget* w : widgets) h->addWidget(w);
  return h;
}

QLabel* section(const char* title) {
  auto* l = new QLabel(QString("<b>%1</b>").arg(title));
  l->setContentsMargins(0, 6, 0, 0);
  return l;
}

std::string text(const QComboBox* c) { return c->currentText().toStdString(); }
void setText(QComboBox* c, std::string_view value) {
  c->setCurrentText(QString::fromUtf8(value.data(), value.size()));
}

}  // namespace

SetupPanel::SetupPanel(const ExperimentConfig& config, QWidget* parent)
    : QGroupBox("Experiment file (Apply restarts)", parent) {
  Editors& e = editors_;
  auto* form = new QFormLayout(this);

  form->addRow(section("Network and schedule"));
  e.hidden = new QSpinBox;
  e.hidden->setRange(0, 200);
  form->addRow("hidden neurons (6 in, 3 out)", e.hidden);
  e.activation = choice({"tanh", "logistic"});
  form->addRow("activation", e.activation);
  e.propagation = new QSpinBox;
  e.propagation->setRange(1, 100);
  e.propagation->setSuffix(" ms");
  e.propagation->setToolTip("A whole number of the plant's 1 ms sensor periods");
  form->addRow("propagation period", e.propagation);
  e.learning = new QSpinBox;
  e.learning->setRange(1, 1000);
  e.learning->setSuffix(" x P");
  e.learning->setToolTip("A whole number of propagation periods (1: learn after every P)");
  form->addRow("learning period", e.learning);
  e.weightMin = number("network.init.weights");
  e.weightMax = number("network.init.weights");
  form->addRow("initial weights", row({e.weightMin, e.weightMax}));
  e.initRule = choice({"table3", "scaled"});
  e.initRule->setToolTip(
      "table3: weights uniform in the range above (Table III); scaled: the generic start, weights uniform in "
      "+-gain / sqrt(n), T log-uniform");
  form->addRow("initialisation", e.initRule);
  e.initGain = number("network.init.gain");
  form->addRow("scaled: gain", e.initGain);
  e.tauMin = number("network.init.tau_min_s");
  e.tauMax = number("network.init.tau_max_s");
  form->addRow("initial T from, to", row({e.tauMin, e.tauMax}));
  e.seed = new QSpinBox;
  e.seed->setRange(0, 1000000);
  form->addRow("seed", e.seed);

  form->addRow(section("Error injection"));
  e.errorMode = choice({"paper", "sensitivity", "closed_loop"});
  e.errorMode->setToolTip(
      "paper: e = F (eq. 4); sensitivity: F weighted by the position loop's response; closed_loop: "
      "the backward pass through a model of the loop (docs/experiment.md)");
  form->addRow("error injection", e.errorMode);
  for (auto*& g : e.gain) g = number("error.gain");
  form->addRow("gains X Y Z", row({e.gain[0], e.gain[1], e.gain[2]}));
  e.forceScale = number("error.force_scale_N");
  form->addRow("force input scale", e.forceScale);
  e.forceInput = choice({"measured", "push_estimate"});
  e.forceInput->setToolTip(
      "measured: the sensor's forces (the paper); push_estimate: the forces less the "
      "loop model's prediction of what the targets did");
  form->addRow("force inputs", e.forceInput);
  e.identifyDelay = new QCheckBox("the delay");
  e.identifyLoop = new QCheckBox("delay, bandwidths, masses");
  e.identifyDelay->setToolTip(
      "error.model.identify_delay: the loop model's delay, from the plant's response while it stands");
  e.identifyLoop->setToolTip(
      "error.model.identify_loop: the delay and each axis's bandwidth and moving mass");
  form->addRow("identify while standing", row({e.identifyDelay, e.identifyLoop}));
  e.positionCost = number("learning.position_cost");
  e.positionCost->setToolTip("learning.position_cost: the closed-loop cost on the encoder positions");
  form->addRow("closed loop: position cost", e.positionCost);
  e.replay = new QCheckBox("learning in imagination");
  e.replay->setToolTip(
      "learning.replay: needs closed_loop and push_estimate; its settings are the file's "
      "(docs/experiment.md, "
      "\"Replay\")");
  form->addRow("replay", e.replay);

  form->addRow(section("Stages and pushes"));
  e.standS = number("stages.stand_s");
  e.learnS = number("stages.learn_s");
  e.steerS = number("stages.steer_s");
  form->addRow("stand, learn, steer", row({e.standS, e.learnS, e.steerS}));
  e.pushes = new QLineEdit;
  e.pushes->setToolTip("The learning stage's push schedule (steering draws a fresh one of its kind)");
  auto* browse = new QPushButton("...");
  browse->setMaximumWidth(32);
  connect(browse, &QPushButton::clicked, this, [this] {
    const QString path = QFileDialog::getOpenFileName(this, "Push schedule", editors_.pushes->text(),
                                                      "Push schedules (*.json)");
    if (!path.isEmpty()) editors_.pushes->setText(path);
  });
  auto* pushes = new QHBoxLayout;
  pushes->addWidget(e.pushes, 1);
  pushes->addWidget(browse);
  form->addRow("push file", pushes);
  e.steerPushes = new QLineEdit;
  e.steerPushes->setPlaceholderText("the push file's kind");
  e.steerPushes->setToolTip(
      "steer_pushes: the steering stage's kind of push schedule (resources/pushes/biped-toppling.json: the "
      "biped's toppling limit); empty: the push file's. The experiment run's steering and references use it; "
      "the live session pushes on the push file's schedule");
  auto* steer_browse = new QPushButton("...");
  steer_browse->setMaximumWidth(32);
  connect(steer_browse, &QPushButton::clicked, this, [this] {
    const QString path = QFileDialog::getOpenFileName(
        this, "Steering push schedule", editors_.steerPushes->text(), "Push schedules (*.json)");
    if (!path.isEmpty()) editors_.steerPushes->setText(path);
  });
  auto* steer_pushes = new QHBoxLayout;
  steer_pushes->addWidget(e.steerPushes, 1);
  steer_pushes->addWidget(steer_browse);
  form->addRow("steering push file", steer_pushes);

  form->addRow(section("Learning rule and guards"));
  e.maxWindow = new QSpinBox;
  if (const ExperimentKey* k = find_experiment_key("learning.max_window"))
    e.maxWindow->setRange(static_cast<int>(k->lo), static_cast<int>(k->hi));
  e.maxWindow->setToolTip("learning.max_window: the history's size; W_T can change up to it while running");
  form->addRow("max window", e.maxWindow);
  e.stepRule = choice({"gradient", "normalized"});
  form->addRow("step rule", e.stepRule);
  e.beta1 = number("learning.beta1");
  e.beta2 = number("learning.beta2");
  form->addRow("normalized: beta1, beta2", row({e.beta1, e.beta2}));
  e.etaDecay = number("learning.eta_decay_s");
  e.etaDecay->setToolTip("learning.eta_decay_s: eta / (1 + t / this); 0: constant");
  e.clipNorm = number("learning.clip_norm");
  e.clipNorm->setToolTip("learning.clip_norm: the gradient's norm at most this; 0: no clipping");
  form->addRow("eta decay, clip norm", row({e.etaDecay, e.clipNorm}));
  e.averageS = number("learning.average_s");
  e.averageS->setToolTip(
      "learning.average_s: steer with the parameters' average over this time; 0: the last");
  form->addRow("parameter average", e.averageS);
  e.guardWindow = number("learning.guard.window_s");
  e.guardRevert = number("learning.guard.revert_above");
  e.guardWindow->setToolTip("learning.guard.window_s: 0 turns the guard off");
  e.guardRevert->setToolTip(
      "learning.guard.revert_above: back to the best set when a window is this much worse");
  form->addRow("guard: window, revert above", row({e.guardWindow, e.guardRevert}));
  e.tripWindow = number("learning.guard.trip_window_s");
  e.tripAbove = number("learning.guard.trip_above");
  e.tripWindow->setToolTip("learning.guard.trip_window_s: 0 turns the trip off");
  form->addRow("trip: window, above", row({e.tripWindow, e.tripAbove}));

  e.more = new QPushButton("More settings (every other key of the file)");
  e.more->setCheckable(true);
  e.moreBox = new QWidget;  // its editors come after the main fields' keys are bound
  e.moreBox->hide();
  connect(e.more, &QPushButton::toggled, e.moreBox, &QWidget::setVisible);
  form->addRow(e.more);
  form->addRow(e.moreBox);

  auto* apply = new QPushButton("Apply (restarts)");
  connect(apply, &QPushButton::clicked, this, &SetupPanel::applyRequested);
  form->addRow(apply);
  e.message = new QLabel;
  e.message->setWordWrap(true);
  e.message->setStyleSheet("color: #c0392b;");
  form->addRow(e.message);

  // Each field and the key it writes, in the file's units.
  auto value = [](const QDoubleSpinBox* b) { return [b] { return nlohmann::json(b->value()); }; };
  auto chosen = [](const QComboBox* c) { return [c] { return nlohmann::json(text(c)); }; };
  auto checked = [](const QCheckBox* c) { return [c] { return nlohmann::json(c->isChecked()); }; };
  bind("network.topology", [&e] { return nlohmann::json{6, e.hidden->value(), 3}; });
  bind("network.activation", chosen(e.activation));
  bind("periods.propagation_s",
       [this] { return nlohmann::json(editors_.propagation->value() * sensorPeriod_s_); });
  bind("periods.learning_s", [this] {
    return nlohmann::json(editors_.learning->value() * (editors_.propagation->value() * sensorPeriod_s_));
  });
  bind("network.init.weights", [&e] { return nlohmann::json{e.weightMin->value(), e.weightMax->value()}; });
  bind("network.init.rule", chosen(e.initRule));
  bind("network.init.gain", value(e.initGain));
  bind("network.init.tau_min_s", value(e.tauMin));
  bind("network.init.tau_max_s", value(e.tauMax));
  bind("seed", [&e] { return nlohmann::json(e.seed->value()); });
  bind("error.mode", chosen(e.errorMode));
  bind("error.gain", [&e] {
    return nlohmann::json{e.gain[0]->value(), e.gain[1]->value(), e.gain[2]->value()};
  });
  bind("error.force_scale_N", value(e.forceScale));
  bind("network.force_input", chosen(e.forceInput));
  bind("error.model.identify_delay", checked(e.identifyDelay));
  bind("error.model.identify_loop", checked(e.identifyLoop));
  bind("learning.position_cost", value(e.positionCost));
  // Greyed (another mode or input), replay is off: the file's would be refused.
  bind("learning.replay.enabled",
       [&e] { return nlohmann::json(e.replay->isEnabled() && e.replay->isChecked()); });
  bind("stages.stand_s", value(e.standS));
  bind("stages.learn_s", value(e.learnS));
  bind("stages.steer_s", value(e.steerS));
  bind("pushes", [&e] { return nlohmann::json(e.pushes->text().toStdString()); });
  bind("steer_pushes", [&e] {
    const std::string path = e.steerPushes->text().trimmed().toStdString();
    return path.empty() ? nlohmann::json(nullptr) : nlohmann::json(path);
  });
  bind("learning.max_window", [&e] { return nlohmann::json(e.maxWindow->value()); });
  bind("learning.step_rule", chosen(e.stepRule));
  bind("learning.beta1", value(e.beta1));
  bind("learning.beta2", value(e.beta2));
  bind("learning.eta_decay_s", value(e.etaDecay));
  bind("learning.clip_norm", value(e.clipNorm));
  bind("learning.average_s", value(e.averageS));
  bind("learning.guard.window_s", value(e.guardWindow));
  bind("learning.guard.revert_above", value(e.guardRevert));
  bind("learning.guard.trip_window_s", value(e.tripWindow));
  bind("learning.guard.trip_above", value(e.tripAbove));
  buildMoreSettings(e.moreBox);  // every key not bound above

  for (QComboBox* c : {e.errorMode, e.forceInput, e.initRule, e.stepRule})
    connect(c, &QComboBox::currentTextChanged, this, [this] { greyWhatDoesNotApply(); });
  connect(e.replay, &QCheckBox::toggled, this, [this] { greyWhatDoesNotApply(); });
  show(config);
}

void SetupPanel::bind(std::string key, std::function<nlohmann::json()> read) {
  fields_.push_back({std::move(key), std::move(read), {}, nullptr, {}});
}

void SetupPanel::show(const ExperimentConfig& c) {
  const ControllerSettings& k = c.controller;
  const LearnerSettings& s = k.learner;
  const double learning_s = c.schedule.learning_period_s();
  Editors& e = editors_;
  sensorPeriod_s_ = c.schedule.sensor_period_s;
  e.hidden->setValue(k.spec.topology.hidden);
  setText(e.activation, to_string(k.spec.activation));
  e.propagation->setValue(c.schedule.sensor_per_propagation);
  e.learning->setValue(c.schedule.propagation_per_learning);
  e.weightMin->setValue(c.init.weight_min);
  e.weightMax->setValue(c.init.weight_max);
  setText(e.initRule, to_string(c.init.rule));
  e.initGain->setValue(c.init.gain);
  e.tauMin->setValue(c.init.tau_min);
  e.tauMax->setValue(c.init.tau_max);
  e.seed->setValue(static_cast<int>(c.seed));
  setText(e.errorMode, to_string(k.error_mode));
  for (int a = 0; a < 3; ++a) e.gain[a]->setValue(k.error_gain[a]);
  e.forceScale->setValue(k.force_scale_N);
  setText(e.forceInput, to_string(k.force_input));
  e.identifyDelay->setChecked(c.identify_delay);
  e.identifyLoop->setChecked(c.identify_loop);
  e.positionCost->setValue(k.position_cost);
  e.replay->setChecked(k.replay.has_value());
  e.standS->setValue(c.stand_s);
  e.learnS->setValue(c.learn_s);
  e.steerS->setValue(c.steer_s);
  e.pushes->setText(QString::fromStdString(c.document.value("pushes", std::string())));
  e.steerPushes->setText(
      c.steer_pushes ? QString::fromStdString(c.document["steer_pushes"].get<std::string>()) : QString());
  e.maxWindow->setValue(k.max_window);
  setText(e.stepRule, to_string(s.step_rule));
  e.beta1->setValue(s.beta1);
  e.beta2->setValue(s.beta2);
  e.etaDecay->setValue(s.eta_decay_updates * learning_s);
  e.clipNorm->setValue(s.clip_norm);
  e.averageS->setValue(k.average_updates * learning_s);
  e.guardWindow->setValue(k.guard_window_s);
  e.guardRevert->setValue(k.guard_revert_above);
  e.tripWindow->setValue(k.trip_window_s);
  e.tripAbove->setValue(k.trip_above);
  for (Field& f : fields_)
    if (f.show) f.show(c);
  greyWhatDoesNotApply();
  for (Field& f : fields_) f.shown = f.read();
}

std::vector<std::string> SetupPanel::keys() const {
  std::vector<std::string> out;
  for (const Field& f : fields_) out.push_back(f.key);
  return out;
}

Settings SetupPanel::changes() const {
  Settings out;
  for (const Field& f : fields_) {
    if (f.editor && !f.editor->isEnabled()) continue;  // greyed: it does not apply
    if (nlohmann::json now = f.read(); now != f.shown) out.emplace_back(f.key, std::move(now));
  }
  return out;
}

void SetupPanel::greyWhatDoesNotApply() {
  Editors& e = editors_;
  const std::string mode = text(e.errorMode), input = text(e.forceInput);
  const bool scaled = text(e.initRule) == "scaled";
  e.weightMin->setEnabled(!scaled);
  e.weightMax->setEnabled(!scaled);
  e.initGain->setEnabled(scaled);
  const bool normalized = text(e.stepRule) == "normalized";
  e.beta1->setEnabled(normalized);
  e.beta2->setEnabled(normalized);
  // The loop model serves the sensitivity and closed-loop modes and the push estimate.
  const bool model = mode != "paper" || input == "push_estimate";
  e.identifyDelay->setEnabled(model);
  e.identifyLoop->setEnabled(model);
  e.positionCost->setEnabled(mode == "closed_loop");
  e.replay->setEnabled(mode == "closed_loop" && input == "push_estimate");
  greyMore(e.replay->isEnabled() && e.replay->isChecked(), model);
}

}  // namespace robian
