#include "app/workbench/main_window.h"

#include "app/workbench/references_panel.h"
#include "app/workbench/setup_panel.h"
#include "widgets/learning_curve.h"

#include <QAction>
#include <QApplication>
#include <QCheckBox>
#include <QCloseEvent>
#include <QComboBox>
#include <QDateTime>
#include <QDoubleSpinBox>
#include <QFile>
#include <QFileDialog>
#include <QFileInfo>
#include <QFormLayout>
#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QLineEdit>
#include <QMenuBar>
#include <QMessageBox>
#include <QPushButton>
#include <QRegularExpression>
#include <QRegularExpressionValidator>
#include <QScrollArea>
#include <QSettings>
#include <QShortcut>
#include <QSignalBlocker>
#include <QSpinBox>
#include <QSplitter>
#include <QStatusBar>
#include <QTabWidget>
#include <QTableWidget>
#include <QTimer>
#include <QVBoxLayout>
#include <chrono>
#include <cmath>

#include "engine/network_file.h"
#include "plant/link/link_plant.h"
#include "widgets/network_view.h"
#include "widgets/scope.h"
#include "widgets/timing_lanes.h"

namespace robian {
namespace {

const QColor kAxisColor[3] = {QColor(255, 90, 80), QColor(120, 200, 255), QColor(120, 240, 120)};
const char* kAxisName[3] = {"X", "Y", "Z"};

double wall_seconds() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

}  // namespace

MainWindow::MainWindow(const ExperimentConfig& config, QWidget* parent)
    : QMainWindow(parent), model_(config) {
  setWindowTitle("ROBIAN Workbench");

  auto* splitter = new QSplitter;
  auto* panel = new QWidget;
  buildParameterPanel(panel);
  auto* scroll = new QScrollArea;  // the panel is taller than small screens
  scroll->setWidget(panel);
  scroll->setWidgetResizable(true);
  scroll->setHorizontalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
  scroll->setMinimumWidth(panel->sizeHint().width() + 24);
  splitter->addWidget(scroll);

  auto* tabs = tabs_ = new QTabWidget;
  auto* scopes = new QWidget;
  auto* grid = new QGridLayout(scopes);
  forces_ = new Scope("Forces at the sensor (F_Y less the weight)", "N");
  moments_ = new Scope("Moments at O0", "N m");
  outputs_ = new Scope("Targets (network outputs) and measured positions", "m");
  cost_ = new Scope("Instantaneous cost (eq. 1, scaled forces)", "");
  external_ = new Scope("External forces on the trunk", "N");
  for (int a = 0; a < 3; ++a) {
    forces_->addChannel(QString("F_%1").arg(kAxisName[a]), kAxisColor[a]);
    moments_->addChannel(QString("M_%1").arg(kAxisName[a]), kAxisColor[a]);
    external_->addChannel(QString("push %1").arg(kAxisName[a]), kAxisColor[a]);
  }
  for (int a = 0; a < 3; ++a) {
    outputs_->addChannel(QString("target %1").arg(kAxisName[a]), kAxisColor[a]);
    outputs_->addChannel(QString("position %1").arg(kAxisName[a]), kAxisColor[a].darker(170));
  }
  cost_->addChannel("cost", QColor(255, 220, 90));
  cost_->addChannel("windowed E (x 100)", QColor(255, 120, 255));
  grid->addWidget(forces_, 0, 0);
  grid->addWidget(outputs_, 0, 1);
  grid->addWidget(external_, 1, 0);
  grid->addWidget(cost_, 1, 1);
  tabs->addTab(scopes, "Oscilloscopes");
  tabs->addTab(moments_, "Moments");

  auto* timing = new QWidget;
  auto* timingLayout = new QVBoxLayout(timing);
  lanes_ = new TimingLanes;
  auto* laneBar = new QHBoxLayout;
  laneBar->addWidget(new QLabel("Task activity (Fig. 9, 11), red = overrun or late; window"));
  auto* laneWindow = new QDoubleSpinBox;
  laneWindow->setRange(1.0, 2000.0);
  laneWindow->setValue(250.0);
  laneWindow->setSuffix(" ms");
  laneWindow->setToolTip(
      "Shorter windows show the tasks' durations (microseconds here, milliseconds in the paper)");
  connect(laneWindow, qOverload<double>(&QDoubleSpinBox::valueChanged), this,
          [this](double ms) { lanes_->setWindowSeconds(ms * 1e-3); });
  laneBar->addWidget(laneWindow);
  laneBar->addStretch(1);
  timingLayout->addLayout(laneBar);
  timingLayout->addWidget(lanes_, 2);
  timingTable_ = new QTableWidget(static_cast<int>(Task::kCount), 6);
  timingTable_->setHorizontalHeaderLabels({"task", "count", "mean (us)", "p99 (us)", "max (us)", "late"});
  timingTable_->verticalHeader()->hide();
  timingTable_->horizontalHeader()->setSectionResizeMode(QHeaderView::Stretch);
  timingTable_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  for (int t = 0; t < static_cast<int>(Task::kCount); ++t)
    timingTable_->setItem(t, 0,
                          new QTableWidgetItem(QString::fromUtf8(to_string(static_cast<Task>(t)).data())));
  timingLayout->addWidget(new QLabel("Fig. 10, live"));
  timingLayout->addWidget(timingTable_, 1);
  tabs->addTab(timing, "Task timing");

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
  curveLayout->addWidget(curve_, 1);
  tabs->addTab(curveTab, "Learning curve");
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

void MainWindow::buildParameterPanel(QWidget* panel) {
  auto* layout = new QVBoxLayout(panel);
  const ControllerConfig& k = model_.config().controller;

  auto* run = new QGroupBox("Run");
  auto* runLayout = new QGridLayout(run);
  startButton_ = new QPushButton("Start");
  pauseButton_ = new QPushButton("Pause");
  stopButton_ = new QPushButton("Stop");
  startButton_->setToolTip("Start or resume the propagation and learning threads (F5)");
  stopButton_->setToolTip("Stop and start over: the torso at rest, a fresh network");
  connect(startButton_, &QPushButton::clicked, this, &MainWindow::start);
  connect(pauseButton_, &QPushButton::clicked, this, &MainWindow::pause);
  connect(stopButton_, &QPushButton::clicked, this, &MainWindow::stop);
  runLayout->addWidget(startButton_, 0, 0);
  runLayout->addWidget(pauseButton_, 0, 1);
  runLayout->addWidget(stopButton_, 0, 2);
  learn_ = new QCheckBox("Learn (off: frozen, steering)");
  learn_->setChecked(true);
  connect(learn_, &QCheckBox::toggled, this,
          [this](bool on) { model_.session().controller().set_learning(on); });
  runLayout->addWidget(learn_, 1, 0, 1, 3);
  auto* reset = new QPushButton("Reset network");
  reset->setToolTip("Replace the network by a fresh Table III draw (the next seed)");
  connect(reset, &QPushButton::clicked, this, [this] {
    const auto& spec = model_.session().controller().config().spec;
    model_.session().controller().replace_parameters(
        initial_parameters(spec, model_.config().init, model_.config().seed + ++resetDraws_));
  });
  runLayout->addWidget(reset, 2, 0, 1, 3);
  auto* experiment = new QPushButton("Run the experiment (§6)");
  experiment->setToolTip(QString("From rest: stand %1 s, learn %2 s, then steer with the network frozen")
                             .arg(model_.config().stand_s)
                             .arg(model_.config().learn_s));
  connect(experiment, &QPushButton::clicked, this, &MainWindow::runExperiment);
  runLayout->addWidget(experiment, 3, 0, 1, 3);
  stage_ = new QLabel;
  runLayout->addWidget(stage_, 4, 0, 1, 3);
  layout->addWidget(run);

  auto* algorithm = new QGroupBox("Learning, live (§3.2)");
  auto* form = new QFormLayout(algorithm);
  eta_ = new QDoubleSpinBox;
  eta_->setDecimals(6);
  eta_->setRange(1e-6, 10.0);
  eta_->setSingleStep(0.0005);
  eta_->setValue(k.learner.eta);
  eta_->setToolTip("Learning step (eq. 10); takes effect at the next learning iteration");
  form->addRow("eta", eta_);
  window_ = new QSpinBox;
  window_->setRange(1, k.max_window);
  window_->setValue(k.learner.window);
  window_->setToolTip(
      QString("W_T, stored states back-propagated through: 1 to %1 (the history)").arg(k.max_window));
  form->addRow("W_T", window_);
  connect(eta_, qOverload<double>(&QDoubleSpinBox::valueChanged), this, [this] { applyLearnerSettings(); });
  connect(window_, qOverload<int>(&QSpinBox::valueChanged), this, [this] { applyLearnerSettings(); });
  parameterMessage_ = new QLabel;
  parameterMessage_->setWordWrap(true);
  parameterMessage_->setStyleSheet("color: #c0392b;");
  form->addRow(parameterMessage_);
  layout->addWidget(algorithm);

  references_ = new ReferencesPanel(model_.config());
  connect(references_, &ReferencesPanel::computed, this, [this](const References& r) {
    if (r.learning_curves) curve_->setReferences(*r.learning_curves);
  });
  layout->addWidget(references_);
  setupPanel_ = new SetupPanel(model_.config());
  connect(setupPanel_, &SetupPanel::applyRequested, this, [this] {
    if (const QString error = applySetup(); !error.isEmpty()) setupPanel_->editors().message->setText(error);
  });
  layout->addWidget(setupPanel_);

  auto* plant = new QGroupBox("Plant (Apply restarts)");
  auto* plantForm = new QFormLayout(plant);
  plant_ = new QComboBox;
  plant_->addItem("ODE simulation of the torso");
  plant_->addItem("Board over the link (UDP)");
  plantForm->addRow("plant", plant_);
  boardAddress_ = new QLineEdit("127.0.0.1:9000");
  boardAddress_->setValidator(new QRegularExpressionValidator(
      QRegularExpression(R"(^\d{1,3}(\.\d{1,3}){3}:\d{1,5}$)"), boardAddress_));
  boardAddress_->setToolTip("The board's ADDRESS:PORT (robian-board, or the robot's server board)");
  plantForm->addRow("board", boardAddress_);
  keyFile_ = new QLineEdit;
  keyFile_->setPlaceholderText("none: unauthenticated");
  auto* browse = new QPushButton("...");
  connect(browse, &QPushButton::clicked, this, [this] {
    const QString path = QFileDialog::getOpenFileName(this, "Key file");
    if (!path.isEmpty()) keyFile_->setText(path);
  });
  auto* keyRow = new QHBoxLayout;
  keyRow->addWidget(keyFile_);
  keyRow->addWidget(browse);
  plantForm->addRow("key file", keyRow);
  auto linkFields = [this] {
    const bool link = plant_->currentIndex() == 1;
    boardAddress_->setEnabled(link);
    keyFile_->setEnabled(link);
  };
  connect(plant_, qOverload<int>(&QComboBox::currentIndexChanged), this, linkFields);
  linkFields();
  layout->addWidget(plant);

  auto* pushes = pushesBox_ = new QGroupBox("Pushes on the trunk (C1)");
  auto* pushLayout = new QGridLayout(pushes);
  pushAmplitude_ = new QDoubleSpinBox;
  pushAmplitude_->setRange(0.5, model_.config().pushes.toppling_limit_N);
  pushAmplitude_->setValue(15.0);
  pushAmplitude_->setSuffix(" N");
  pushDuration_ = new QDoubleSpinBox;
  pushDuration_->setRange(0.02, 5.0);
  pushDuration_->setSingleStep(0.05);
  pushDuration_->setValue(0.3);
  pushDuration_->setSuffix(" s");
  pushLayout->addWidget(new QLabel("amplitude"), 0, 0);
  pushLayout->addWidget(pushAmplitude_, 0, 1, 1, 2);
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
      connect(b, &QPushButton::clicked, this, [this, a, sign] { push(a, sign); });
      auto* shortcut = new QShortcut(QKeySequence(Qt::CTRL | static_cast<Qt::Key>(key)), this);
      connect(shortcut, &QShortcut::activated, this, [this, a, sign] { push(a, sign); });
      pushLayout->addWidget(b, 2 + a, sign < 0 ? 1 : 2);
    }
  autoPushes_ = new QCheckBox("automatic schedule (the experiment's)");
  autoPushes_->setChecked(true);
  connect(autoPushes_, &QCheckBox::toggled, this,
          [this](bool on) { model_.session().set_scheduled_pushes(on); });
  pushLayout->addWidget(autoPushes_, 5, 0, 1, 3);
  layout->addWidget(pushes);

  auto* view = new QGroupBox("View");
  auto* viewForm = new QFormLayout(view);
  scopeWindow_ = new QDoubleSpinBox;
  scopeWindow_->setRange(0.5, 120.0);
  scopeWindow_->setValue(10.0);
  scopeWindow_->setSuffix(" s");
  connect(scopeWindow_, qOverload<double>(&QDoubleSpinBox::valueChanged), this, [this](double s) {
    for (Scope* scope : {forces_, moments_, outputs_, cost_, external_}) scope->setWindowSeconds(s);
  });
  viewForm->addRow("time window", scopeWindow_);
  auto* pauseAll = new QPushButton("Pause / resume plots (P)");
  pauseAll->setShortcut(QKeySequence(Qt::Key_P));
  connect(pauseAll, &QPushButton::clicked, this, [this] {
    const bool pause = !forces_->paused();
    for (Scope* scope : {forces_, moments_, outputs_, cost_, external_}) scope->setPaused(pause);
  });
  viewForm->addRow(pauseAll);
  layout->addWidget(view);
  layout->addStretch(1);
}

QString MainWindow::applySetup() {
  ExperimentConfig c = setupPanel_->edited(model_.config());
  ControllerConfig& k = c.controller;
  k.learner.eta = eta_->value();
  k.learner.window = window_->value();
  std::unique_ptr<EngineSession> next;
  try {
    c.validate();
    PlantFactory factory;
    if (plant_->currentIndex() == 1) {
      BoardChoice board{boardAddress_->text().toStdString(), keyFile_->text().toStdString()};
      board.connect_timeout_s = 2.0;  // the window waits for it
      factory = board_plant_factory(c, board);
    }
    model_.session().pause();  // a board serves one client: the old session's link must not hold it
    next = std::make_unique<EngineSession>(c, factory);  // checks everything, connects
  } catch (const std::exception& e) {
    return QString::fromUtf8(e.what());
  }
  model_.replace(std::move(next), c);
  references_->setExperiment(model_.config(), plant_->currentIndex() == 0);
  curve_->clearReferences();
  curve_->setWindowSeconds(model_.config().learning_curve_window_s);
  pushesBox_->setEnabled(plant_->currentIndex() == 0);  // a board's pushes are people's
  clearScopes();
  model_.session().controller().set_learning(learn_->isChecked());
  model_.session().set_scheduled_pushes(autoPushes_->isChecked());
  network_->setParameters(model_.session().controller().config().spec,
                          model_.session().controller().parameters());
  setupPanel_->editors().message->clear();
  statusBar()->showMessage("applied: a fresh network, the torso at rest; press Start", 5000);
  updateStatus();
  return {};
}

void MainWindow::buildMenus() {
  QMenu* file = menuBar()->addMenu("&File");
  file->addAction("&Load network...", QKeySequence::Open, this, [this] {
    const QString path = QFileDialog::getOpenFileName(this, "Load network", QString(), "Networks (*.json)");
    if (path.isEmpty()) return;
    if (const QString error = loadNetworkFrom(path); !error.isEmpty())
      QMessageBox::warning(this, "Load network", error);
  });
  file->addAction("&Save network...", QKeySequence::Save, this, [this] {
    const QString path =
        QFileDialog::getSaveFileName(this, "Save network", "network.json", "Networks (*.json)");
    if (path.isEmpty()) return;
    if (const QString error = saveNetworkTo(path); !error.isEmpty())
      QMessageBox::warning(this, "Save network", error);
  });
  recentMenu_ = file->addMenu("Recent networks");
  updateRecentMenu();
  file->addSeparator();
  file->addAction("&Record to CSV...", this, [this] {
    if (recording()) {
      stopRecording();
      return;
    }
    const QString path = QFileDialog::getSaveFileName(this, "Record", "trace.csv", "CSV (*.csv)");
    if (path.isEmpty()) return;
    if (const QString error = startRecording(path); !error.isEmpty())
      QMessageBox::warning(this, "Record", error);
  });
  file->addAction("&Export visible force range...", this, [this] {
    const QString path = QFileDialog::getSaveFileName(this, "Export", "forces.csv", "CSV (*.csv)");
    if (path.isEmpty()) return;
    QFile f(path);
    if (!f.open(QIODevice::WriteOnly | QIODevice::Text)) {
      QMessageBox::warning(this, "Export", path + ": " + f.errorString());
      return;
    }
    f.write(forces_->visibleRangeCsv().toUtf8());
  });
  file->addAction("Save force plot as &PNG...", this, [this] {
    const QString path = QFileDialog::getSaveFileName(this, "Save plot", "forces.png", "PNG (*.png)");
    if (!path.isEmpty() && !forces_->savePng(path))
      QMessageBox::warning(this, "Save plot", path + ": cannot write");
  });
  file->addSeparator();
  file->addAction("&Quit", QKeySequence::Quit, this, &QWidget::close);
  QMenu* run = menuBar()->addMenu("&Run");
  run->addAction("&Start", QKeySequence(Qt::Key_F5), this, &MainWindow::start);
  run->addAction("&Pause", QKeySequence(Qt::Key_F6), this, &MainWindow::pause);
  run->addAction("S&top", QKeySequence(Qt::Key_F7), this, &MainWindow::stop);
}

void MainWindow::start() {
  model_.session().start();
  updateStatus();
}

void MainWindow::pause() {
  model_.session().pause();
  updateStatus();
}

void MainWindow::stop() {
  model_.session().stop();
  afterReset();
}

// The window's half of a session that starts over: new streams to follow, the panel's settings
// on the new controller, counters from zero.
void MainWindow::afterReset() {
  model_.restarted();
  clearScopes();
  network_->setParameters(model_.session().controller().config().spec,
                          model_.session().controller().parameters());
  applyLearnerSettings();
  model_.session().controller().set_learning(learn_->isChecked());
  model_.session().set_scheduled_pushes(autoPushes_->isChecked());
  updateStatus();
}

// A session that starts over starts its time at 0: the scopes start over with it.
void MainWindow::clearScopes() {
  for (Scope* scope : {forces_, moments_, outputs_, cost_, external_}) scope->clear();
}

void MainWindow::showTab(int index) { tabs_->setCurrentIndex(index); }

void MainWindow::runExperiment() {
  learn_->setChecked(false);  // stand still first
  autoPushes_->setChecked(true);
  model_.session().start_experiment();  // the stages switch on the engine's clock
  afterReset();
}

// The engine switched the experiment's stage: the window follows (the learning box, the
// learning curve, a marker on the plots).
void MainWindow::followStage(Stage now) {
  const QSignalBlocker quiet(learn_);  // the engine has set learning already
  if (now == Stage::kLearn) {
    learn_->setChecked(true);
    curve_->restart();
    markSettingsChange("learning on");
  } else if (now == Stage::kSteer) {
    learn_->setChecked(false);
    markSettingsChange("frozen: steering");
  }
}

void MainWindow::markSettingsChange(const QString& text) {
  for (Scope* scope : {forces_, outputs_, cost_}) scope->addMarker(model_.session().plant_time(), text);
}

void MainWindow::push(int axis, int sign) {
  model_.session().push(static_cast<Axis>(axis), sign * pushAmplitude_->value(), pushDuration_->value());
}

void MainWindow::applyLearnerSettings() {
  LearnerSettings s = model_.session().controller().learner_settings();
  s.eta = eta_->value();
  s.window = window_->value();
  try {
    model_.session().controller().set_learner_settings(s);
    parameterMessage_->clear();
  } catch (const std::invalid_argument& e) {
    parameterMessage_->setText(QString::fromUtf8(e.what()));
  }
}

void MainWindow::drainTelemetry() {
  const bool learning_stage = model_.shown_stage() == Stage::kLearn;
  const double learn_start = StagePlan(model_.config()).start(Stage::kLearn);
  const WorkbenchModel::Changes changes = model_.drain(
      [&](const StepSample& s, double windowed) {
        if (learning_stage) curve_->addSample(s.time - learn_start, s.force);
        for (int a = 0; a < 3; ++a) {
          forces_->append(a, s.time, s.force[a]);
          moments_->append(a, s.time, s.moment[a]);
          external_->append(a, s.time, s.external[a]);
          outputs_->append(2 * a, s.time, s.target[a]);
          outputs_->append(2 * a + 1, s.time, s.position[a]);
        }
        cost_->append(0, s.time, s.cost);
        cost_->append(1, s.time, 100.0 * windowed);
      },
      [&](const TaskEvent& e) { lanes_->append(e); });
  if (changes.stage) followStage(*changes.stage);
  if (changes.settings) markSettingsChange(QString("W_T %1, eta %2").arg(changes.window).arg(changes.eta));
  for (Scope* scope : {forces_, moments_, outputs_, cost_, external_}) scope->refresh();
  lanes_->update();
  const double now = wall_seconds();
  if (now - lastStatusTime_ > 0.5) updateStatus();
}

void MainWindow::updateStatus() {
  const double now = wall_seconds();
  const auto& counters = model_.session().controller().counters();
  loopRate_ = model_.loop_rate(now);
  lastStatusTime_ = now;
  const bool running = model_.session().running();
  startButton_->setEnabled(!running);
  pauseButton_->setEnabled(running);
  const QString learning = model_.session().controller().learning() ? "learning" : "frozen (steering)";
  QString stage;
  const double now_t = model_.session().plant_time();
  const StagePlan plan(model_.config());
  const Stage shown = model_.shown_stage();
  if (shown == Stage::kStand)
    stage = QString("<br>experiment: stand %1 / %2 s").arg(now_t, 0, 'f', 1).arg(plan.length(Stage::kStand));
  if (shown == Stage::kLearn)
    stage = QString("<br>experiment: learning %1 / %2 s")
                .arg(now_t - plan.start(Stage::kLearn), 0, 'f', 1)
                .arg(plan.length(Stage::kLearn));
  if (shown == Stage::kSteer) stage = "<br>experiment: steering, network frozen";
  stage_->setText(QString("<b>%1</b>, %2%3").arg(running ? "running" : "stopped", learning, stage));
  QString text =
      QString("t = %1 s   P: %2 Hz   W_T %3, eta %4   updates %5   deadline misses %6   dropped telemetry %7")
          .arg(model_.session().plant_time(), 0, 'f', 1)
          .arg(loopRate_, 0, 'f', 0)
          .arg(model_.session().controller().effective_window())
          .arg(model_.session().controller().effective_eta())
          .arg(counters.applied.load())
          .arg(model_.timing().total_deadline_misses())
          .arg(model_.lost_telemetry());
  if (const auto* link = dynamic_cast<const LinkPlant*>(&model_.session().plant())) {
    text += "   " + QString::fromStdString(link->status());
  }
  if (model_.session().controller().config().guard_window_s > 0)
    text += QString("   guard: %1 windows, %2 reverts, %3 holds, last %4 of none")
                .arg(counters.guard_windows.load())
                .arg(counters.guard_reverts.load())
                .arg(counters.guard_holds.load())
                .arg(counters.guard_last_ratio.load(), 0, 'f', 2);
  for (const auto& w : model_.session().warnings()) text += "   warning: " + QString::fromStdString(w);
  status_->setText(text);
  for (int t = 0; t < static_cast<int>(Task::kCount); ++t) {
    const TimingSummary& summary = model_.timing();
    const DurationStats& d = summary.duration[t];
    const QStringList cells = {QString::number(d.count()), QString::number(1e6 * d.mean(), 'f', 2),
                               QString::number(1e6 * d.percentile(0.99), 'f', 2),
                               QString::number(1e6 * d.max(), 'f', 2),
                               QString::number(summary.overruns[t] + summary.deadline_misses[t])};
    for (int c = 0; c < cells.size(); ++c) {
      if (!timingTable_->item(t, c + 1)) timingTable_->setItem(t, c + 1, new QTableWidgetItem);
      timingTable_->item(t, c + 1)->setText(cells[c]);
    }
  }
  network_->setParameters(model_.session().controller().config().spec,
                          model_.session().controller().parameters());
}

bool MainWindow::hasUnsavedNetwork() const { return model_.unsaved(); }

QString MainWindow::saveNetworkTo(const QString& path) {
  NetworkDocument doc;
  doc.spec = model_.session().controller().config().spec;
  doc.parameters = model_.session().controller().parameters();
  const std::uint64_t version = model_.session().controller().parameter_version();
  doc.metadata["created_by"] = "\"robian-workbench\"";
  doc.metadata["parameter_version"] = std::to_string(version);
  try {
    save_network(path.toStdString(), doc);
  } catch (const std::exception& e) {
    return QString::fromUtf8(e.what());
  }
  model_.mark_saved();
  addRecent(path);
  statusBar()->showMessage("saved " + path, 4000);
  return {};
}

QString MainWindow::loadNetworkFrom(const QString& path) {
  // Everything is checked before the running experiment is touched.
  try {
    const NetworkDocument doc = load_network(path.toStdString());
    check_network_shape(doc, model_.session().controller().config().spec, path.toStdString());
    model_.session().controller().replace_parameters(doc.parameters);
    model_.mark_saved();
  } catch (const std::exception& e) {
    return QString::fromUtf8(e.what());
  }
  addRecent(path);
  statusBar()->showMessage("loaded " + path + (learn_->isChecked() ? "" : " (frozen)"), 4000);
  return {};
}

QString MainWindow::startRecording(const QString& path) {
  try {
    model_.start_recording(path.toStdString());  // robian run's trace.csv columns
  } catch (const std::runtime_error& e) {
    recordLabel_->hide();
    return QString::fromUtf8(e.what());
  }
  recordLabel_->setText("REC " + QFileInfo(path).fileName());
  recordLabel_->show();
  return {};
}

void MainWindow::stopRecording() {
  if (const std::string error = model_.stop_recording(); !error.empty())
    statusBar()->showMessage(QString::fromStdString(error), 10000);
  if (recordLabel_) recordLabel_->hide();
}

void MainWindow::addRecent(const QString& path) {
  QSettings settings("ROBIAN", "Workbench");
  QStringList recent = settings.value("recentNetworks").toStringList();
  recent.removeAll(path);
  recent.prepend(path);
  while (recent.size() > 8) recent.removeLast();
  settings.setValue("recentNetworks", recent);
  updateRecentMenu();
}

void MainWindow::updateRecentMenu() {
  recentMenu_->clear();
  const QStringList recent = QSettings("ROBIAN", "Workbench").value("recentNetworks").toStringList();
  for (const QString& path : recent)
    recentMenu_->addAction(path, this, [this, path] {
      if (const QString error = loadNetworkFrom(path); !error.isEmpty())
        QMessageBox::warning(this, "Load network", error);
    });
  recentMenu_->setEnabled(!recent.isEmpty());
}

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
  event->accept();
}

}  // namespace robian
