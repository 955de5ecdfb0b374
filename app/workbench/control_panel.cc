#include "app/workbench/control_panel.h"

#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFileDialog>
#include <QFormLayout>
#include <QGridLayout>
#include <QHBoxLayout>
#include <QKeySequence>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QRegularExpression>
#include <QRegularExpressionValidator>
#include <QShortcut>
#include <QSpinBox>

namespace robian {
namespace {
const char* kAxisName[3] = {"X", "Y", "Z"};
}  // namespace

ControlPanel::ControlPanel(const ExperimentConfig& config, QWidget* shortcuts) : QObject(shortcuts) {
  const ControllerSettings& k = config.controller;

  run_ = new QGroupBox("Run");
  auto* runLayout = new QGridLayout(run_);
  start_ = new QPushButton("Start");
  pause_ = new QPushButton("Pause");
  auto* stop = new QPushButton("Stop");
  start_->setToolTip("Start or resume the propagation and learning threads (F5)");
  stop->setToolTip("Stop and start over: the torso at rest, a fresh network");
  connect(start_, &QPushButton::clicked, this, &ControlPanel::startRequested);
  connect(pause_, &QPushButton::clicked, this, &ControlPanel::pauseRequested);
  connect(stop, &QPushButton::clicked, this, &ControlPanel::stopRequested);
  runLayout->addWidget(start_, 0, 0);
  runLayout->addWidget(pause_, 0, 1);
  runLayout->addWidget(stop, 0, 2);
  learn_ = new QCheckBox("Learn (off: frozen, steering)");
  learn_->setChecked(true);
  connect(learn_, &QCheckBox::toggled, this, &ControlPanel::learningToggled);
  runLayout->addWidget(learn_, 1, 0, 1, 3);
  auto* reset = new QPushButton("Reset network");
  reset->setToolTip("Replace the network by a fresh Table III draw (the next seed)");
  connect(reset, &QPushButton::clicked, this, &ControlPanel::resetNetworkRequested);
  runLayout->addWidget(reset, 2, 0, 1, 3);
  auto* experiment = new QPushButton("Run the experiment (§6)");
  experiment->setToolTip(
      QString("robian run's experiment on the applied setup and seed: stand %1 s and learn %2 s on a fresh "
              "torso, then steer %3 s on another with the network frozen, beside none, the reflex and the "
              "oracle; the result table at the end (the Experiment tab). Stop ends it.")
          .arg(config.stand_s)
          .arg(config.learn_s)
          .arg(config.steer_s));
  connect(experiment, &QPushButton::clicked, this, &ControlPanel::experimentRequested);
  runLayout->addWidget(experiment, 3, 0, 1, 2);
  scheduler_ = new QComboBox;
  scheduler_->addItems({"lockstep", "real time"});
  scheduler_->setToolTip(
      "lockstep: one thread on a virtual clock, as fast as the machine allows, the same figures as robian "
      "run --lockstep bit for bit; real time: the two tasks on the clock (a board always runs in real time)");
  runLayout->addWidget(scheduler_, 3, 2);
  auto* live = new QPushButton("Stages on the live torso");
  live->setToolTip(
      QString("The experiment's stages on this session's torso, from rest: stand %1 s, learn %2 s, "
              "then steer with the network frozen, for as long as it runs (pushes by hand welcome)")
          .arg(config.stand_s)
          .arg(config.learn_s));
  connect(live, &QPushButton::clicked, this, &ControlPanel::liveStagesRequested);
  runLayout->addWidget(live, 4, 0, 1, 3);
  stage_ = new QLabel;
  runLayout->addWidget(stage_, 5, 0, 1, 3);

  learning_ = new QGroupBox("Learning, live (§3.2)");
  auto* form = new QFormLayout(learning_);
  eta_ = new QDoubleSpinBox;
  eta_->setDecimals(6);
  eta_->setRange(1e-6, 10.0);
  eta_->setStepType(QAbstractSpinBox::AdaptiveDecimalStepType);  // a click is 10 % or less, at any size
  eta_->setValue(k.learner.eta);
  eta_->setToolTip("Learning step (eq. 10); takes effect at the next learning iteration");
  form->addRow("eta", eta_);
  window_ = new QSpinBox;
  window_->setRange(1, k.max_window);
  window_->setValue(k.learner.window);
  window_->setToolTip(
      QString("W_T, stored states back-propagated through: 1 to %1 (the history)").arg(k.max_window));
  form->addRow("W_T", window_);
  connect(eta_, qOverload<double>(&QDoubleSpinBox::valueChanged), this, &ControlPanel::learnerSettingsEdited);
  connect(window_, qOverload<int>(&QSpinBox::valueChanged), this, &ControlPanel::learnerSettingsEdited);
  parameterMessage_ = new QLabel;
  parameterMessage_->setWordWrap(true);
  parameterMessage_->setStyleSheet("color: #c0392b;");
  form->addRow(parameterMessage_);

  plant_ = new QGroupBox("Plant (Apply restarts)");
  auto* plantForm = new QFormLayout(plant_);
  plantChooser_ = new QComboBox;
  plantChooser_->addItem("ODE simulation: the experiment's plant file");
  plantChooser_->addItem("Board over the link (UDP)");
  plantChooser_->addItem("ODE simulation of the whole biped, standing");
  plantChooser_->addItem("ODE simulation of the trunk, bolted down");
  plantChooser_->setToolTip(
      "The simulation runs the experiment's plant file (a torso's or a biped's), or the shipped biped "
      "(robian-biped.json) or bolted trunk (robian-torso.json) instead: Apply writes it as the "
      "experiment's plant");
  plantForm->addRow("plant", plantChooser_);
  boardAddress_ = new QLineEdit("127.0.0.1:9000");
  boardAddress_->setValidator(new QRegularExpressionValidator(
      QRegularExpression(R"(^\d{1,3}(\.\d{1,3}){3}:\d{1,5}$)"), boardAddress_));
  boardAddress_->setToolTip("The board's ADDRESS:PORT (robian-board, or the robot's server board)");
  plantForm->addRow("board", boardAddress_);
  keyFile_ = new QLineEdit;
  keyFile_->setPlaceholderText("none: unauthenticated");
  auto* browse = new QPushButton("...");
  connect(browse, &QPushButton::clicked, this, [this] {
    const QString path = QFileDialog::getOpenFileName(plant_, "Key file");
    if (!path.isEmpty()) keyFile_->setText(path);
  });
  auto* keyRow = new QHBoxLayout;
  keyRow->addWidget(keyFile_);
  keyRow->addWidget(browse);
  plantForm->addRow("key file", keyRow);
  boardPushes_ = new QCheckBox("push it on the experiment's schedule");
  boardPushes_->setToolTip(
      "An emulated board that takes its client's pushes (robian-board --client-pushes): the schedule "
      "and the push buttons push it as they push the simulation, and the references are computed. "
      "A robot's board takes none: people push it.");
  plantForm->addRow("pushes", boardPushes_);
  auto linkFields = [this] {
    boardAddress_->setEnabled(boardChosen());
    keyFile_->setEnabled(boardChosen());
    boardPushes_->setEnabled(boardChosen());
  };
  connect(plantChooser_, qOverload<int>(&QComboBox::currentIndexChanged), this, linkFields);
  linkFields();

  pushes_ = new QGroupBox("Pushes on the trunk (C1)");
  auto* pushLayout = new QGridLayout(pushes_);
  pushForce_ = new QDoubleSpinBox;
  pushForce_->setRange(0.5, config.pushes.toppling_limit_N);
  pushForce_->setValue(15.0);
  pushForce_->setSuffix(" N");
  pushDuration_ = new QDoubleSpinBox;
  pushDuration_->setRange(0.02, 5.0);
  pushDuration_->setSingleStep(0.05);
  pushDuration_->setValue(0.3);
  pushDuration_->setSuffix(" s");
  pushLayout->addWidget(new QLabel("amplitude"), 0, 0);
  pushLayout->addWidget(pushForce_, 0, 1, 1, 2);
  pushLayout->addWidget(new QLabel("duration"), 1, 0);
  pushLayout->addWidget(pushDuration_, 1, 1, 1, 2);
  for (int a = 0; a < 3; ++a)
    for (int sign : {-1, +1}) {
      auto* b = new QPushButton(QString("%1%2").arg(sign < 0 ? "-" : "+").arg(kAxisName[a]));
      const int key = Qt::Key_1 + 2 * a + (sign > 0);
      b->setToolTip(QString("Push along %1%2 now (Ctrl+%3)")
                        .arg(sign < 0 ? "-" : "+")
                        .arg(kAxisName[a])
                        .arg(2 * a + (sign > 0) + 1));
      connect(b, &QPushButton::clicked, this, [this, a, sign] { emit pushRequested(a, sign); });
      auto* shortcut = new QShortcut(QKeySequence(Qt::CTRL | static_cast<Qt::Key>(key)), shortcuts);
      connect(shortcut, &QShortcut::activated, this, [this, a, sign] { emit pushRequested(a, sign); });
      pushLayout->addWidget(b, 2 + a, sign < 0 ? 1 : 2);
    }
  autoPushes_ = new QCheckBox("automatic schedule (the experiment's)");
  autoPushes_->setChecked(true);
  connect(autoPushes_, &QCheckBox::toggled, this, &ControlPanel::scheduleToggled);
  pushLayout->addWidget(autoPushes_, 5, 0, 1, 3);
  standUp_ = new QPushButton("Stand up");
  standUp_->setToolTip(
      "The biped stands up again at its posture, at rest (it does so by itself a moment "
      "after a fall: fall.stand_up_after_s)");
  connect(standUp_, &QPushButton::clicked, this, &ControlPanel::standUpRequested);
  pushLayout->addWidget(standUp_, 6, 0, 1, 3);

  view_ = new QGroupBox("View");
  auto* viewForm = new QFormLayout(view_);
  auto* plotWindow = new QDoubleSpinBox;
  plotWindow->setRange(0.5, 120.0);
  plotWindow->setValue(10.0);
  plotWindow->setSuffix(" s");
  connect(plotWindow, qOverload<double>(&QDoubleSpinBox::valueChanged), this,
          &ControlPanel::plotWindowChanged);
  viewForm->addRow("time window", plotWindow);
  auto* pauseAll = new QPushButton("Pause / resume plots (P)");
  pauseAll->setShortcut(QKeySequence(Qt::Key_P));
  connect(pauseAll, &QPushButton::clicked, this, &ControlPanel::plotsPauseToggled);
  viewForm->addRow(pauseAll);
}

bool ControlPanel::boardChosen() const { return plantChooser_->currentIndex() == 1; }

std::optional<std::string> ControlPanel::shippedPlantChosen() const {
  switch (plantChooser_->currentIndex()) {
    case 2:
      return "plant/robian-biped.json";
    case 3:
      return "plant/robian-torso.json";
    default:
      return std::nullopt;
  }
}
double ControlPanel::pushForce() const { return pushForce_->value(); }
double ControlPanel::pushDuration() const { return pushDuration_->value(); }

void ControlPanel::setRunning(bool running) {
  start_->setEnabled(!running);
  pause_->setEnabled(running);
}

}  // namespace robian
