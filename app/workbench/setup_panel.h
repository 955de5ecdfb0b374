// The workbench's setup panel: the experiment file's settings that a running session cannot
// take (the network's shape, its schedule and initialisation, the seed, the error injection and
// its loop model, the stages, the push file, the step rule, the guard, ...). Each field is bound to
// a key of the experiment file (docs/experiment.md, "Configuration"): Apply, File > Save
// experiment as and File > Open experiment all go through the experiment document, so that the
// file's checks name what is wrong and a saved file runs in `robian run` unchanged. A field that
// does not apply to the chosen mode, rule or input is greyed.
#pragma once

#include <QGroupBox>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "runtime/experiment.h"

class QCheckBox;
class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QLineEdit;
class QPushButton;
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
    // The stages, the pushes, the learner's rule and guards, the loop model.
    QDoubleSpinBox *standS = nullptr, *learnS = nullptr, *steerS = nullptr;
    QLineEdit *pushes = nullptr, *steerPushes = nullptr;
    QSpinBox* maxWindow = nullptr;
    QComboBox* stepRule = nullptr;
    QDoubleSpinBox *beta1 = nullptr, *beta2 = nullptr, *etaDecay = nullptr, *clipNorm = nullptr;
    QDoubleSpinBox *positionCost = nullptr, *averageS = nullptr;
    QDoubleSpinBox *guardWindow = nullptr, *guardRevert = nullptr, *tripWindow = nullptr,
                   *tripAbove = nullptr;
    QCheckBox *identifyDelay = nullptr, *identifyLoop = nullptr, *replay = nullptr;
    QLabel* message = nullptr;  // where the main window shows why Apply failed
    // "More settings": every other key of the file (replay's, the reflex's class, the loop
    // model's errors, the learner's bounds and kinds, the compared mode, ...), by key path.
    QPushButton* more = nullptr;  // shows or hides them
    QWidget* moreBox = nullptr;
    std::map<std::string, QWidget*> byKey;  // "learning.replay.eta" -> its editor
  };

  explicit SetupPanel(const ExperimentConfig& config, QWidget* parent = nullptr);

  Editors& editors() { return editors_; }
  // Shows `config`'s values (a file opened, or what Apply made): every field untouched.
  void show(const ExperimentConfig& config);
  // The fields changed since show(), as the experiment file's settings (key path, value), for
  // with_settings(): an untouched field writes nothing, so a value the file holds more precisely
  // than its field shows stays as the file has it.
  Settings changes() const;
  // Every key path a field writes ("learning.eta" is the learner panel's, not here).
  std::vector<std::string> keys() const;

 signals:
  void applyRequested();

 private:
  struct Field {
    std::string key;                       // "learning.eta"
    std::function<nlohmann::json()> read;  // the editors' value, as the file writes it
    nlohmann::json shown;                  // what read() gave right after show()
    // The more settings' editor, and how it shows a config's value (in the file's units). A
    // greyed one writes nothing: it does not apply.
    QWidget* editor = nullptr;
    std::function<void(const ExperimentConfig&)> show;
  };
  void bind(std::string key, std::function<nlohmann::json()> read);
  void buildMoreSettings(QWidget* box);
  // Greys the more settings of replay (off) and of the loop model (not used).
  void greyMore(bool replay, bool loop_model);
  void greyWhatDoesNotApply();

  Editors editors_;
  std::vector<Field> fields_;
  double sensorPeriod_s_ = 0.001;  // the plant's step: the propagation period's unit
};

}  // namespace robian
