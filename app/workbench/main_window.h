// The workbench's main window: the paper's supervision interface (§5.1) over an EngineSession.
// Every algorithm parameter in view, Start / Pause / Stop, learning on or off, pushes,
// oscilloscopes of forces, outputs, cost and task timing, the network, and network files; and
// the experiment of `robian run` with its result table and report.
//
// It reads the engine only through the session's command API and telemetry streams: a
// display timer drains the streams into storage the widgets own, so neither side ever waits
// for the other.
#pragma once

#include <QMainWindow>
#include <QSize>
#include <QString>
#include <QStringList>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "app/workbench/scopes_panel.h"
#include "app/workbench/setup_panel.h"
#include "app/workbench/timing_panel.h"
#include "app/workbench/workbench_model.h"
#include "runtime/experiment.h"
#include "runtime/session.h"
#include "runtime/trace.h"

class QAction;
class QCheckBox;
class QComboBox;
class QDoubleSpinBox;
class QGroupBox;
class QLineEdit;
class QLabel;
class QMenu;
class QPushButton;
class QScrollArea;
class QSpinBox;
class QTabWidget;
class QTableWidget;
class QTimer;

namespace robian {

class ExperimentPanel;
class LearningCurve;
class LearningPanel;
class NetworkView;
class ControlPanel;
class ReferencesPanel;
class RobotView;
class Scope;
class TimingLanes;

class MainWindow : public QMainWindow {
  Q_OBJECT

 public:
  explicit MainWindow(const ExperimentConfig& config, QWidget* parent = nullptr);
  ~MainWindow() override;

  EngineSession& session() { return model_.session(); }
  WorkbenchModel& model() { return model_; }

  // What the File menu's dialogs call; each returns an empty string or the error to show.
  QString saveNetworkTo(const QString& path);
  QString loadNetworkFrom(const QString& path);
  QString startRecording(const QString& path);
  void stopRecording();
  bool recording() const { return model_.recording(); }

  // The plots File > Export plot offers ("forces", "outputs", "external", "cost", "moments",
  // "timing", "network", "learning curve"), and one of them by name (nullptr if none).
  QStringList plotNames() const;
  QWidget* plot(const QString& name) const;
  // Exports a plot: an image or a document at `size` (by the suffix: .png .jpg .bmp .pdf .svg),
  // or a scope's shown range as CSV (.csv). An empty string, or the error.
  QString exportPlotTo(const QString& name, const QString& path, QSize size);

  // The widgets, for tests.
  ScopesPanel* scopes() const { return scopes_; }
  RobotView* robot() const { return robot_; }
  Scope* forceScope() const { return scopes_->forces(); }
  Scope* outputScope() const { return scopes_->outputs(); }
  Scope* costScope() const { return scopes_->cost(); }
  Scope* externalScope() const { return scopes_->external(); }
  TimingLanes* timingLanes() const { return timing_->lanes(); }
  QDoubleSpinBox* etaBox() const;
  QSpinBox* windowBox() const;
  QLabel* parameterMessage() const;
  QLabel* statusText() const { return status_; }
  QLabel* learningText() const { return learningInfo_; }  // the learning curve tab's read-out
  // The references panel (none, the reflex, the oracle on the steering schedule).
  ReferencesPanel* references() const { return references_; }
  // The learning-curve tab (filled during the experiment's learning stage) and its axis chooser.
  LearningCurve* learningCurve() const { return curve_; }
  // The learning tab: each learning iteration's criterion, gradient, step, parameters and events.
  LearningPanel* learning() const { return learning_; }
  // The experiment tab: robian run's experiment, its progress and its result.
  ExperimentPanel* experiment() const { return experiment_; }
  QComboBox* schedulerChooser() const;
  // Writes the last experiment's report.json; an empty string, or the error.
  QString saveReportTo(const QString& path);
  QComboBox* learningCurveAxis() const { return curveAxis_; }
  // Applies the setup panel (the experiment file's fields) and the learner's eta and W_T: a new
  // session, or the error to show (the file's check, naming its key) with nothing changed.
  QString applySetup();
  // File > Open experiment: a new session on the file, the panel showing it; or the error, with
  // nothing changed.
  QString openExperimentFrom(const QString& path);
  // File > Open run: a run's directory (robian run --out, a sweep's runs/ID, an interrupted run's
  // trace.csv.partial): its trace in the scopes with a time slider and in the learning curve, its
  // report in the Experiment tab. Read and checked whole first: an error changes nothing.
  QString openRunFrom(const QString& dir);
  // File > Overlay a trace: another run's trace.csv (or its directory) or a reference's
  // (robian run --reference-traces: reference-reflex.csv ...) over the scopes as dashed curves,
  // up to ScopesPanel::kMaxOverlays; File > Clear overlays removes them. An empty string, or the
  // error (the file's, naming its line), with nothing changed.
  QString overlayFrom(const QString& path);
  // File > Save experiment as: the applied experiment with the panel's and the learner's fields as
  // shown, checked first; `robian run --config` runs the file unchanged. Or the error.
  QString saveExperimentTo(const QString& path);
  SetupPanel::Editors& setup() { return setupPanel_->editors(); }
  SetupPanel* setupPanel() const { return setupPanel_; }
  QComboBox* plantChooser() const;
  QLineEdit* boardAddress() const;
  QLineEdit* keyFile() const;
  QCheckBox* boardPushes() const;
  QGroupBox* pushesBox() const;
  // The experiment's stage, as the engine last switched it (runtime/stages.h).
  Stage stage() const { return model_.session().stage(); }
  bool hasUnsavedNetwork() const;
  // Skip the "unsaved network" question on close (tests, --no-prompt).
  void setPromptOnClose(bool on) { promptOnClose_ = on; }

 public slots:
  void start();
  void pause();
  void stop();
  // The experiment of `robian run` on the applied setup (its seed, eta and W_T), in lockstep or
  // in real time as the Run box says (a board: in real time): the live session pauses, the
  // scopes follow the run, and its result table fills the Experiment tab at the end. Stop ends it.
  // An empty string, or why it could not start (also in the status bar).
  QString runExperiment();
  // The experiment's stages on the live session's torso instead, from rest: stand (learning
  // off), learn, then steer frozen, for as long as it runs. Start/Pause/Stop still apply.
  void runLiveStages();
  // Shows one of the right-hand tabs: 0 oscilloscopes, 1 moments, 2 task timing, 3 network,
  // 4 learning curve, 5 experiment, 6 robot, 7 learning.
  void showTab(int index);
  void push(int axis, int sign);
  // Drains the telemetry and refreshes the views (the display timer calls it).
  void drainTelemetry();

 protected:
  void closeEvent(QCloseEvent* event) override;

 private:
  void buildParameterPanel(QWidget* panel);
  void buildMenus();
  Settings learnerChanges() const;            // eta and W_T, where they differ from the file's
  ExperimentConfig editedExperiment() const;  // the applied one with every field as shown; throws
  QString applyExperiment(const ExperimentConfig& config);
  void showTorso(const ExperimentConfig& config);  // the robot view's geometry
  std::vector<std::pair<QString, QWidget*>> plots() const;
  void applyLearnerSettings();
  void updateStatus();
  void updateRecentMenu();
  void addRecent(const QString& path);
  void followStage(Stage now);
  void afterReset();
  void clearScopes();
  void markSettingsChange(const QString& text);

  WorkbenchModel model_;
  std::uint64_t resetDraws_ = 0;
  bool promptOnClose_ = true;

  ScopesPanel* scopes_ = nullptr;
  TimingPanel* timing_ = nullptr;
  NetworkView* network_ = nullptr;
  ControlPanel* controls_ = nullptr;
  QLabel *status_ = nullptr, *recordLabel_ = nullptr, *learningInfo_ = nullptr;
  ReferencesPanel* references_ = nullptr;
  ExperimentPanel* experiment_ = nullptr;
  RobotView* robot_ = nullptr;
  std::optional<Trace> reviewed_;  // File > Open run's trace, while it is reviewed
  QString overlayDir_;             // where File > Overlay looks first: the reviewed run's
  LearningCurve* curve_ = nullptr;
  LearningPanel* learning_ = nullptr;
  QComboBox* curveAxis_ = nullptr;
  QMenu* recentMenu_ = nullptr;
  SetupPanel* setupPanel_ = nullptr;
  QTimer* timer_ = nullptr;
  QTabWidget* tabs_ = nullptr;
  QScrollArea* panelScroll_ = nullptr;  // the left column

  double lastStatusTime_ = 0.0, loopRate_ = 0.0;
};

}  // namespace robian
