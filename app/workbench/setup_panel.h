// The workbench's setup panel: what shapes the network and its schedule (hidden neurons,
// activation, periods, initialisation rule and ranges, seed, error injection, force inputs).
// Edited here and applied together by Apply, which restarts the session (a different network
// cannot take over a running one): the main window builds the new session from edited().
#pragma once

#include <QGroupBox>

#include "engine/runtime/experiment.h"

class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QSpinBox;

namespace robian {

class SetupPanel : public QGroupBox {
  Q_OBJECT

 public:
  struct Editors {
    QSpinBox *hidden = nullptr, *propagation = nullptr, *learning = nullptr, *seed = nullptr;
    QComboBox *activation = nullptr, *errorMode = nullptr, *initRule = nullptr, *forceInput = nullptr;
    QDoubleSpinBox *weightMin = nullptr, *weightMax = nullptr, *tauMax = nullptr, *forceScale = nullptr;
    QDoubleSpinBox *initGain = nullptr, *tauMin = nullptr;
    QDoubleSpinBox* gain[3] = {nullptr, nullptr, nullptr};
    QLabel* message = nullptr;  // where the main window shows why Apply failed
  };

  explicit SetupPanel(const ExperimentConfig& config, QWidget* parent = nullptr);

  Editors& editors() { return editors_; }
  // `base` with the editors' values; not validated (the new session checks everything).
  ExperimentConfig edited(const ExperimentConfig& base) const;

 signals:
  void applyRequested();

 private:
  Editors editors_;
};

}  // namespace robian
