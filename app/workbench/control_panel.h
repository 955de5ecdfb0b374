// The workbench's controls, as the paper's supervision interface has them (§5.1): Start, Pause,
// Stop, learning on or off, a fresh network, the experiment of §6 (robian run's, or its stages on
// the live torso); eta and W_T, live; the plant
// (the ODE torso or the board over the link); pushes on the trunk by hand and the automatic
// schedule; the plots' time window. Each group is a box of its own, which the window lays out
// among the other panels; actions go out as signals, values are read from the editors.
#pragma once

#include <optional>
#include <string>

#include <QGroupBox>
#include <QObject>

#include "runtime/experiment.h"

class QCheckBox;
class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QLineEdit;
class QPushButton;
class QSpinBox;
class QWidget;

namespace robian {

class ControlPanel : public QObject {
  Q_OBJECT

 public:
  // The editors start from the experiment's values; `shortcuts` receives the push shortcuts.
  ControlPanel(const ExperimentConfig& config, QWidget* shortcuts);

  QGroupBox* runBox() const { return run_; }
  QGroupBox* learningBox() const { return learning_; }
  QGroupBox* plantBox() const { return plant_; }
  QGroupBox* pushesBox() const { return pushes_; }
  QPushButton* standUp() const { return standUp_; }
  QGroupBox* viewBox() const { return view_; }

  QCheckBox* learn() const { return learn_; }
  QCheckBox* scheduledPushes() const { return autoPushes_; }
  QDoubleSpinBox* eta() const { return eta_; }
  QSpinBox* window() const { return window_; }
  QLabel* parameterMessage() const { return parameterMessage_; }
  QLabel* stage() const { return stage_; }
  QComboBox* plantChooser() const { return plantChooser_; }
  QLineEdit* boardAddress() const { return boardAddress_; }
  QLineEdit* keyFile() const { return keyFile_; }
  QCheckBox* boardPushes() const { return boardPushes_; }
  // The experiment's scheduler: 0 lockstep, 1 real time.
  QComboBox* scheduler() const { return scheduler_; }
  bool boardChosen() const;
  // A shipped plant file chosen instead of the experiment's (relative to the resources).
  std::optional<std::string> shippedPlantChosen() const;
  double pushForce() const;
  double pushDuration() const;
  void setRunning(bool running);  // Start or Pause enabled

 signals:
  void startRequested();
  void pauseRequested();
  void stopRequested();
  void experimentRequested();  // robian run's experiment
  void liveStagesRequested();  // the stages on this session's torso
  void resetNetworkRequested();
  void learningToggled(bool on);
  void scheduleToggled(bool on);
  void learnerSettingsEdited();
  void pushRequested(int axis, int sign);
  void standUpRequested();
  void plotWindowChanged(double seconds);
  void plotsPauseToggled();

 private:
  QGroupBox *run_ = nullptr, *learning_ = nullptr, *plant_ = nullptr, *pushes_ = nullptr, *view_ = nullptr;
  QPushButton *start_ = nullptr, *pause_ = nullptr, *standUp_ = nullptr;
  QCheckBox *learn_ = nullptr, *autoPushes_ = nullptr;
  QDoubleSpinBox *eta_ = nullptr, *pushForce_ = nullptr, *pushDuration_ = nullptr;
  QSpinBox* window_ = nullptr;
  QLabel *parameterMessage_ = nullptr, *stage_ = nullptr;
  QComboBox *plantChooser_ = nullptr, *scheduler_ = nullptr;
  QLineEdit *boardAddress_ = nullptr, *keyFile_ = nullptr;
  QCheckBox* boardPushes_ = nullptr;
};

}  // namespace robian
