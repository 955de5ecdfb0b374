#include "app/workbench/setup_panel.h"

#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QPushButton>
#include <QSpinBox>

namespace robian {

// The parameters that shape the network and its schedule: edited here, applied together by
// Apply, which restarts the session (a different network cannot take over a running one).
SetupPanel::SetupPanel(const ExperimentConfig& config, QWidget* parent)
    : QGroupBox("Network and schedule (Apply restarts)", parent) {
  const ControllerConfig& k = config.controller;
  auto* form = new QFormLayout(this);
  editors_.hidden = new QSpinBox;
  editors_.hidden->setRange(0, 200);
  editors_.hidden->setValue(k.spec.topology.hidden);
  form->addRow("hidden neurons (6 in, 3 out)", editors_.hidden);
  editors_.activation = new QComboBox;
  editors_.activation->addItems({"tanh", "logistic"});
  editors_.activation->setCurrentText(QString::fromUtf8(to_string(k.spec.activation).data()));
  form->addRow("activation", editors_.activation);
  editors_.propagation = new QSpinBox;
  editors_.propagation->setRange(1, 100);
  editors_.propagation->setSuffix(" ms");
  editors_.propagation->setValue(config.schedule.sensor_per_propagation);
  editors_.propagation->setToolTip("A whole number of 1 ms sensor periods");
  form->addRow("propagation period", editors_.propagation);
  editors_.learning = new QSpinBox;
  editors_.learning->setRange(1, 1000);
  editors_.learning->setSuffix(" x P");
  editors_.learning->setValue(config.schedule.propagation_per_learning);
  editors_.learning->setToolTip("A whole number of propagation periods (1: learn after every P)");
  form->addRow("learning period", editors_.learning);
  auto range = [](double lo, double hi, double value, int decimals) {
    auto* b = new QDoubleSpinBox;
    b->setDecimals(decimals);
    b->setRange(lo, hi);
    b->setValue(value);
    return b;
  };
  editors_.weightMin = range(-100, 100, config.init.weight_min, 2);
  editors_.weightMax = range(-100, 100, config.init.weight_max, 2);
  auto* weights = new QHBoxLayout;
  weights->addWidget(editors_.weightMin);
  weights->addWidget(editors_.weightMax);
  form->addRow("initial weights", weights);
  editors_.initRule = new QComboBox;
  editors_.initRule->addItems({"table3", "scaled"});
  editors_.initRule->setCurrentText(QString::fromUtf8(to_string(config.init.rule).data()));
  editors_.initRule->setToolTip(
      "table3: weights uniform in the range above (Table III); scaled: the generic start, weights uniform in "
      "+-gain / sqrt(n), T log-uniform");
  form->addRow("initialisation", editors_.initRule);
  editors_.initGain = range(0, 100, config.init.gain, 2);
  form->addRow("scaled: gain", editors_.initGain);
  editors_.tauMin = range(0, 100, config.init.tau_min, 3);
  editors_.tauMin->setSuffix(" s");
  editors_.tauMax = range(0.002, 100, config.init.tau_max, 3);
  editors_.tauMax->setSuffix(" s");
  auto* taus = new QHBoxLayout;
  taus->addWidget(editors_.tauMin);
  taus->addWidget(editors_.tauMax);
  form->addRow("initial T from, to", taus);
  editors_.seed = new QSpinBox;
  editors_.seed->setRange(0, 1000000);
  editors_.seed->setValue(static_cast<int>(config.seed));
  form->addRow("seed", editors_.seed);
  editors_.errorMode = new QComboBox;
  editors_.errorMode->addItems({"paper", "sensitivity", "closed_loop"});
  editors_.errorMode->setCurrentText(QString::fromUtf8(to_string(k.error_mode).data()));
  editors_.errorMode->setToolTip(
      "paper: e = F (eq. 4); sensitivity: F weighted by the position loop's response; closed_loop: "
      "the backward pass through a model of the loop (docs/experiment.md)");
  form->addRow("error injection", editors_.errorMode);
  auto* gains = new QHBoxLayout;
  for (int a = 0; a < 3; ++a) {
    editors_.gain[a] = range(-100, 100, k.error_gain[a], 3);
    gains->addWidget(editors_.gain[a]);
  }
  form->addRow("gains X Y Z", gains);
  editors_.forceScale = range(0.1, 1000, k.force_scale_N, 1);
  editors_.forceScale->setSuffix(" N");
  form->addRow("force input scale", editors_.forceScale);
  editors_.forceInput = new QComboBox;
  editors_.forceInput->addItems({"measured", "push_estimate"});
  editors_.forceInput->setCurrentText(QString::fromUtf8(to_string(k.force_input).data()));
  editors_.forceInput->setToolTip(
      "measured: the sensor's forces (the paper); push_estimate: the forces less the "
      "loop model's prediction of what the targets did");
  form->addRow("force inputs", editors_.forceInput);
  auto* apply = new QPushButton("Apply (restarts)");
  connect(apply, &QPushButton::clicked, this, &SetupPanel::applyRequested);
  form->addRow(apply);
  editors_.message = new QLabel;
  editors_.message->setWordWrap(true);
  editors_.message->setStyleSheet("color: #c0392b;");
  form->addRow(editors_.message);
}

ExperimentConfig SetupPanel::edited(const ExperimentConfig& base) const {
  ExperimentConfig c = base;
  ControllerConfig& k = c.controller;
  const Editors& e = editors_;
  k.spec.topology.hidden = e.hidden->value();
  k.spec.activation = parse_activation(e.activation->currentText().toStdString());
  c.schedule.sensor_per_propagation = e.propagation->value();
  c.schedule.propagation_per_learning = e.learning->value();
  k.spec.dt = c.schedule.propagation_period_s();
  k.sensor_steps_per_propagation = c.schedule.sensor_per_propagation;
  c.init.weight_min = e.weightMin->value();
  c.init.weight_max = e.weightMax->value();
  c.init.tau_max = e.tauMax->value();
  c.init.tau_min = e.tauMin->value();
  c.init.gain = e.initGain->value();
  c.init.rule = parse_init_rule(e.initRule->currentText().toStdString());
  k.force_input = parse_force_input(e.forceInput->currentText().toStdString());
  c.seed = static_cast<std::uint64_t>(e.seed->value());
  c.pushes.seed = c.seed;
  k.error_mode = parse_error_mode(e.errorMode->currentText().toStdString());
  for (int a = 0; a < 3; ++a) k.error_gain[a] = e.gain[a]->value();
  k.force_scale_N = e.forceScale->value();
  // Replay imagines through the closed-loop mode's model with the push estimate as the pushes:
  // another mode or input leaves it out (the file's replay comes back with a reload).
  if (k.error_mode != ErrorMode::kClosedLoop || k.force_input != ForceInput::kPushEstimate) k.replay.reset();
  return c;
}

}  // namespace robian
