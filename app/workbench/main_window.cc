#include "app/workbench/main_window.h"

#include <QAction>
#include <QCheckBox>
#include <QCloseEvent>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFile>
#include <QFileDialog>
#include <QFileInfo>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QMenuBar>
#include <QMessageBox>
#include <QPushButton>
#include <QScrollArea>
#include <QSettings>
#include <QSignalBlocker>
#include <QSpinBox>
#include <QSplitter>
#include <QStatusBar>
#include <QTabWidget>
#include <QTimer>
#include <QVBoxLayout>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>

#include "app/support/install_paths.h"
#include "app/workbench/control_panel.h"
#include "app/workbench/experiment_panel.h"
#include "app/workbench/learning_panel.h"
#include "app/workbench/references_panel.h"
#include "app/workbench/scopes_panel.h"
#include "app/workbench/setup_panel.h"
#include "app/workbench/status_text.h"
#include "app/workbench/timing_panel.h"
#include "base/text_file.h"
#include "plant/link/link_plant.h"
#include "widgets/learning_curve.h"
#include "widgets/network_view.h"
#include "widgets/robot_view.h"
#include "widgets/scope.h"
#include "widgets/timing_lanes.h"
#include "widgets/wheel_guard.h"

namespace robian {

namespace {
// The window says which experiment file it runs.
QString windowTitleFor(const ExperimentConfig& c) {
  const QString file = QString::fromStdString(c.source.filename().string());
  return file.isEmpty() ? QString("ROBIAN Workbench") : QString("ROBIAN Workbench - %1").arg(file);
}

double wall_seconds() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

}  // namespace

MainWindow::MainWindow(const ExperimentConfig& config, QWidget* parent)
    : QMainWindow(parent), model_(config) {
  setWindowTitle(windowTitleFor(config));

  scopes_ = new ScopesPanel;
  auto* splitter = new QSplitter;
  auto* panel = new QWidget;
  buildParameterPanel(panel);
  auto* scroll = panelScroll_ = new QScrollArea;  // the panel is taller than small screens
  scroll->setWidget(panel);
  scroll->setWidgetResizable(true);
  scroll->setHorizontalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
  scroll->setMinimumWidth(panel->sizeHint().width() + 24);
  splitter->addWidget(scroll);

  auto* tabs = tabs_ = new QTabWidget;
  tabs->addTab(scopes_, "Oscilloscopes");
  tabs->addTab(scopes_->moments(), "Moments");

  timing_ = new TimingPanel;
  tabs->addTab(timing_, "Task timing");

  network_ = new NetworkView;
  tabs->addTab(network_, "Network");

  auto* curveTab = new QWidget;
  auto* curveLayout = new QVBoxLayout(curveTab);
  curveAxis_ = new QComboBox;
  curveAxis_->addItems({"X", "Y", "Z"});
  curve_ = new LearningCurve;
  curve_->setWindowSeconds(model_.config().learning_curve_window_s);
  connect(curveAxis_, qOverload<int>(&QComboBox::currentIndexChanged), curve_, &LearningCurve::setAxis);
  auto* curveHead = new QHBoxLayout;
  curveHead->addWidget(
      new QLabel("The experiment's learning stage (Experiment button). None, the reflex and the "
                 "oracle on the same windows come with the references (Compute). Axis:"));
  curveHead->addWidget(curveAxis_);
  curveHead->addStretch();
  curveLayout->addLayout(curveHead);
  learningInfo_ = new QLabel;
  learningInfo_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  curveLayout->addWidget(learningInfo_);
  curveLayout->addWidget(curve_, 1);
  tabs->addTab(curveTab, "Learning curve");
  robot_ = new RobotView;
  learning_ = new LearningPanel;
  experiment_ = new ExperimentPanel(scopes_, curve_, robot_, learning_);
  tabs->addTab(experiment_, "Experiment");
  tabs->addTab(robot_, "Robot");
  tabs->addTab(learning_, "Learning");
  connect(tabs, &QTabWidget::currentChanged, this,
          [this] { learning_->refresh(); });  // drawn only when shown
  showTorso(model_.config());
  // A reviewed run's robot at its slider: the newest step at or before the window's end.
  connect(scopes_, &ScopesPanel::reviewedUntil, this, [this](double t1) {
    if (!reviewed_ || reviewed_->rows.empty()) return;
    const auto& rows = reviewed_->rows;
    auto after = std::upper_bound(rows.begin(), rows.end(), t1,
                                  [](double t, const TraceRow& row) { return t < row.sample.time; });
    robot_->showSample((after == rows.begin() ? *after : *(after - 1)).sample);
    learning_->showUntil(t1);
  });
  connect(scopes_, &ScopesPanel::reviewEnded, this, [this] {
    reviewed_.reset();
    learning_->endReview();
  });
  connect(experiment_, &ExperimentPanel::finished, this, [this](bool ok) {
    showTab(5);
    statusBar()->showMessage(ok ? "the experiment is done: its result is in the Experiment tab"
                                : "the experiment ended without a report (the Experiment tab says why)",
                             8000);
    updateStatus();
  });
  splitter->addWidget(tabs);
  splitter->setStretchFactor(1, 4);
  setCentralWidget(splitter);

  status_ = new QLabel;
  statusBar()->addWidget(status_, 1);
  recordLabel_ = new QLabel;
  recordLabel_->setStyleSheet("color: white; background: #c0392b; padding: 1px 6px; border-radius: 3px;");
  recordLabel_->hide();
  statusBar()->addPermanentWidget(recordLabel_);

  buildMenus();
  WheelGuard::install(this);
  network_->setParameters(model_.session().controller().config().spec,
                          model_.session().controller().parameters());

  timer_ = new QTimer(this);
  timer_->setInterval(33);  // 30 fps
  connect(timer_, &QTimer::timeout, this, &MainWindow::drainTelemetry);
  timer_->start();
  updateStatus();
  resize(1400, 860);
}

MainWindow::~MainWindow() { timer_->stop(); }

QDoubleSpinBox* MainWindow::etaBox() const { return controls_->eta(); }
QSpinBox* MainWindow::windowBox() const { return controls_->window(); }
QLabel* MainWindow::parameterMessage() const { return controls_->parameterMessage(); }
QComboBox* MainWindow::plantChooser() const { return controls_->plantChooser(); }
QLineEdit* MainWindow::boardAddress() const { return controls_->boardAddress(); }
QLineEdit* MainWindow::keyFile() const { return controls_->keyFile(); }
QCheckBox* MainWindow::boardPushes() const { return controls_->boardPushes(); }
QGroupBox* MainWindow::pushesBox() const { return controls_->pushesBox(); }
QComboBox* MainWindow::schedulerChooser() const { return controls_->scheduler(); }

// The left column: the controls' groups, with the references and the setup among them.
void MainWindow::buildParameterPanel(QWidget* panel) {
  auto* layout = new QVBoxLayout(panel);
  controls_ = new ControlPanel(model_.config(), this);
  connect(controls_, &ControlPanel::startRequested, this, &MainWindow::start);
  connect(controls_, &ControlPanel::pauseRequested, this, &MainWindow::pause);
  connect(controls_, &ControlPanel::stopRequested, this, &MainWindow::stop);
  connect(controls_, &ControlPanel::experimentRequested, this, [this] { runExperiment(); });
  connect(controls_, &ControlPanel::liveStagesRequested, this, &MainWindow::runLiveStages);
  connect(controls_, &ControlPanel::resetNetworkRequested, this, [this] {
    const auto& spec = model_.session().controller().config().spec;
    model_.session().controller().replace_parameters(
        initial_parameters(spec, model_.config().init, model_.config().seed + ++resetDraws_));
    network_->resetScales();
  });
  connect(controls_, &ControlPanel::learningToggled, this,
          [this](bool on) { model_.session().controller().set_learning(on); });
  connect(controls_, &ControlPanel::scheduleToggled, this,
          [this](bool on) { model_.session().set_scheduled_pushes(on); });
  connect(controls_, &ControlPanel::learnerSettingsEdited, this, &MainWindow::applyLearnerSettings);
  connect(controls_, &ControlPanel::pushRequested, this, &MainWindow::push);
  connect(controls_, &ControlPanel::standUpRequested, this, [this] {
    statusBar()->showMessage(model_.session().stand_up() ? "the biped stands up" : "this plant cannot fall",
                             3000);
  });
  connect(controls_, &ControlPanel::plotWindowChanged, scopes_, &ScopesPanel::setWindowSeconds);
  connect(controls_, &ControlPanel::plotsPauseToggled, scopes_, &ScopesPanel::togglePause);
  layout->addWidget(controls_->runBox());
  layout->addWidget(controls_->learningBox());

  references_ = new ReferencesPanel(model_.config());
  connect(references_, &ReferencesPanel::computed, this, [this](const References& r) {
    if (r.learning_curves) curve_->setReferences(*r.learning_curves);
  });
  layout->addWidget(references_);
  setupPanel_ = new SetupPanel(model_.config());
  connect(setupPanel_, &SetupPanel::applyRequested, this, [this] {
    if (const QString error = applySetup(); !error.isEmpty()) {
      setupPanel_->editors().message->setText(error);
      // In view, or an Apply refused seems to do nothing: the message sits under the setup's
      // fields, below the fold of the panel at the window's default size.
      QTimer::singleShot(0, this,
                         [this] { panelScroll_->ensureWidgetVisible(setupPanel_->editors().message); });
      statusBar()->showMessage("Apply refused: " + error, 8000);
    }
  });
  layout->addWidget(setupPanel_);
  layout->addWidget(controls_->plantBox());
  layout->addWidget(controls_->pushesBox());
  layout->addWidget(controls_->viewBox());
  layout->addStretch(1);
}

void MainWindow::showTorso(const ExperimentConfig& c) {
  std::array<double, 3> strokes{};
  for (int a = 0; a < 3; ++a) strokes[a] = c.torso.actuator[a].stroke_m;
  robot_->setTorso(c.torso.mass_neutral, strokes, c.torso.push_point);
  std::optional<LegsDrawing> legs;
  if (c.legs) {
    const LegsConfig& l = *c.legs;
    legs = LegsDrawing{l.sensor_height(), l.hip_height(), l.ankle_height_m, l.hip_width_m,
                       l.foot_length_m,   l.foot_width_m, l.foot_height_m,  l.foot_ahead_m};
  }
  robot_->setLegs(legs);
  controls_->standUp()->setEnabled(c.legs && !controls_->boardChosen());
}

Settings MainWindow::learnerChanges() const {
  Settings out;
  const LearnerSettings& s = model_.config().controller.learner;
  if (controls_->eta()->value() != s.eta) out.emplace_back("learning.eta", controls_->eta()->value());
  if (controls_->window()->value() != s.window)
    out.emplace_back("learning.window", controls_->window()->value());
  return out;
}

ExperimentConfig MainWindow::editedExperiment() const {
  Settings settings = setupPanel_->changes();
  for (auto& change : learnerChanges()) settings.push_back(std::move(change));
  if (const auto plant = controls_->shippedPlantChosen())
    settings.emplace_back("plant", app::resource(*plant).string());
  return with_settings(model_.config(), settings);
}

QString MainWindow::applySetup() {
  try {
    return applyExperiment(editedExperiment());
  } catch (const std::exception& e) {
    return QString::fromUtf8(e.what());
  }
}

QString MainWindow::applyExperiment(const ExperimentConfig& c) {
  std::unique_ptr<EngineSession> next;
  try {
    PlantFactory factory;
    if (controls_->boardChosen()) {
      BoardChoice board{controls_->boardAddress()->text().toStdString(),
                        controls_->keyFile()->text().toStdString()};
      board.connect_timeout_s = 2.0;  // the window waits for it
      board.client_pushes = controls_->boardPushes()->isChecked();
      factory = board_plant_factory(c, board);
    }
    model_.session().pause();  // a board serves one client: the old session's link must not hold it
    next = std::make_unique<EngineSession>(c, factory);  // checks everything, connects
  } catch (const std::exception& e) {
    return QString::fromUtf8(e.what());
  }
  model_.replace(std::move(next), c);
  // A robot's pushes are people's: no references, no push buttons; an emulator that takes ours has both.
  const bool ours = model_.session().takes_pushes();
  references_->setExperiment(model_.config(), ours);
  curve_->clearReferences();
  curve_->setWindowSeconds(model_.config().learning_curve_window_s);
  controls_->pushesBox()->setEnabled(ours);
  clearScopes();
  model_.session().controller().set_learning(controls_->learn()->isChecked());
  model_.session().set_scheduled_pushes(controls_->scheduledPushes()->isChecked());
  network_->resetScales();  // a new network: its colour scales fit it again
  network_->setParameters(model_.session().controller().config().spec,
                          model_.session().controller().parameters());
  setupPanel_->show(model_.config());
  showTorso(model_.config());
  controls_->eta()->setValue(model_.config().controller.learner.eta);
  controls_->window()->setValue(model_.config().controller.learner.window);
  setupPanel_->editors().message->clear();
  setWindowTitle(windowTitleFor(model_.config()));
  statusBar()->showMessage("applied: a fresh network, the torso at rest; press Start", 5000);
  updateStatus();
  return {};
}

void MainWindow::start() {
  if (experiment_->running()) {  // one thing in the scopes at a time
    statusBar()->showMessage("the experiment is running: Stop ends it", 5000);
    return;
  }
  scopes_->endReview();  // the live session's samples again
  model_.session().start();
  updateStatus();
}

void MainWindow::pause() {
  model_.session().pause();
  updateStatus();
}

void MainWindow::stop() {
  if (experiment_->running()) {  // Stop ends the experiment first; the session stays as it was
    experiment_->stop();
    return;
  }
  model_.session().stop();
  afterReset();
}

// The window's half of a session that starts over: new streams to follow, the panel's settings
// on the new controller, counters from zero.
void MainWindow::afterReset() {
  model_.restarted();
  clearScopes();
  network_->resetScales();  // a new network: its colour scales fit it again
  network_->setParameters(model_.session().controller().config().spec,
                          model_.session().controller().parameters());
  applyLearnerSettings();
  model_.session().controller().set_learning(controls_->learn()->isChecked());
  model_.session().set_scheduled_pushes(controls_->scheduledPushes()->isChecked());
  updateStatus();
}

// A session that starts over starts its time at 0: the scopes start over with it.
void MainWindow::clearScopes() {
  scopes_->clear();
  learning_->clear();
}

void MainWindow::showTab(int index) { tabs_->setCurrentIndex(index); }

QString MainWindow::runExperiment() {
  if (experiment_->running()) {  // one at a time: a second would wait for the first to stop
    const QString error = "the experiment is running: Stop ends it";
    statusBar()->showMessage(error, 5000);
    return error;
  }
  ExperimentConfig c;
  ExperimentOptions options;
  options.realtime = controls_->scheduler()->currentIndex() == 1;
  try {
    c = with_settings(model_.config(), learnerChanges());  // the applied setup, eta and W_T as shown
    if (controls_->boardChosen()) {  // as robian run --plant link --realtime [--board-pushes]
      BoardChoice board{controls_->boardAddress()->text().toStdString(),
                        controls_->keyFile()->text().toStdString()};
      board.client_pushes = options.plant_takes_pushes = controls_->boardPushes()->isChecked();
      options.plant_factory = board_plant_factory(c, board);
      options.realtime = true;
    }
  } catch (const std::exception& e) {
    const QString error = QString("the experiment cannot run: %1").arg(QString::fromUtf8(e.what()));
    statusBar()->showMessage(error, 10000);
    return error;
  }
  model_.session().pause();  // its samples would mix with the run's (and a board serves one client)
  scopes_->endReview();
  experiment_->run(c, options);
  updateStatus();
  return {};
}

void MainWindow::runLiveStages() {
  if (experiment_->running()) experiment_->stop();
  controls_->learn()->setChecked(false);  // stand still first
  controls_->scheduledPushes()->setChecked(true);
  stop();                               // from rest, the panel's settings applied
  model_.session().start_experiment();  // the stages switch on the engine's clock
}

// The engine switched the experiment's stage: the window follows (the learning box, the
// learning curve, a marker on the plots).
void MainWindow::followStage(Stage now) {
  const QSignalBlocker quiet(controls_->learn());  // the engine has set learning already
  if (now == Stage::kLearn) {
    controls_->learn()->setChecked(true);
    curve_->restart();
    markSettingsChange("learning on");
  } else if (now == Stage::kSteer) {
    controls_->learn()->setChecked(false);
    markSettingsChange("frozen: steering");
  }
}

void MainWindow::markSettingsChange(const QString& text) {
  if (!scopes_->reviewing()) scopes_->mark(model_.session().plant_time(), text);
}

void MainWindow::push(int axis, int sign) {
  model_.session().push(static_cast<Axis>(axis), sign * controls_->pushForce(), controls_->pushDuration());
}

void MainWindow::applyLearnerSettings() {
  LearnerSettings s = model_.session().controller().learner_settings();
  s.eta = controls_->eta()->value();
  s.window = controls_->window()->value();
  try {
    model_.session().controller().set_learner_settings(s);
    controls_->parameterMessage()->clear();
  } catch (const std::invalid_argument& e) {
    controls_->parameterMessage()->setText(QString::fromUtf8(e.what()));
  }
}

void MainWindow::drainTelemetry() {
  const bool experiment = model_.session().stage() != Stage::kFree;
  const double learn_start = StagePlan(model_.config()).start(Stage::kLearn);
  std::optional<StepSample> newest;
  const WorkbenchModel::Changes changes = model_.drain(
      [&](const StepSample& s, double windowed, Stage stage) {
        if (experiment && stage == Stage::kLearn)  // the learning curve: the experiment's learning stage
          curve_->addSample(model_.experiment_time(s.time) - learn_start, s.force);
        if (scopes_->reviewing()) return;  // a reviewed run holds the scopes, the robot and the learning tab
        scopes_->append(s, windowed);
        learning_->appendStep(s, s.time);
        newest = s;
      },
      [&](const TaskEvent& e) { timing_->append(e); },
      [&](const LearnSample& s) {
        if (!scopes_->reviewing()) learning_->appendLearn(s, s.time);
      });
  if (changes.stage) followStage(*changes.stage);
  if (changes.settings) markSettingsChange(QString("W_T %1, eta %2").arg(changes.window).arg(changes.eta));
  if (model_.recording_failed()) stopRecording();  // at once, saying why, not at the user's stop
  scopes_->refresh();
  if (learning_->isVisible()) learning_->refresh();
  if (newest) robot_->showSample(*newest);
  timing_->refresh();
  const double now = wall_seconds();
  if (now - lastStatusTime_ > 0.5) updateStatus();
}

void MainWindow::updateStatus() {
  const double now = wall_seconds();
  loopRate_ = model_.loop_rate(now);
  lastStatusTime_ = now;
  controls_->setRunning(model_.session().running());
  const StatusTexts texts = status_texts(model_, loopRate_);
  controls_->stage()->setText(
      experiment_->running()
          ? QString("<b>experiment (robian run's)</b>: %1").arg(experiment_->progressText())
          : texts.stage);
  status_->setText(texts.status);
  learningInfo_->setText(texts.learning);
  timing_->showSummary(model_.timing());
  network_->setParameters(model_.session().controller().config().spec,
                          model_.session().controller().parameters());
}

bool MainWindow::hasUnsavedNetwork() const { return model_.unsaved(); }

void MainWindow::closeEvent(QCloseEvent* event) {
  if (promptOnClose_ && hasUnsavedNetwork()) {
    const auto answer =
        QMessageBox::question(this, "Quit", "The trained network has not been saved. Quit anyway?",
                              QMessageBox::Save | QMessageBox::Discard | QMessageBox::Cancel);
    if (answer == QMessageBox::Cancel) {
      event->ignore();
      return;
    }
    if (answer == QMessageBox::Save) {
      const QString path =
          QFileDialog::getSaveFileName(this, "Save network", "network.json", "Networks (*.json)");
      if (path.isEmpty() || !saveNetworkTo(path).isEmpty()) {
        event->ignore();
        return;
      }
    }
  }
  model_.session().pause();
  if (model_.recording()) {  // its end, and a write error if there was one, are known before quitting
    if (const std::string error = model_.stop_recording(); !error.empty())
      QMessageBox::warning(this, "Recording", QString::fromStdString(error));
    recordLabel_->hide();
  }
  event->accept();
}

}  // namespace robian
