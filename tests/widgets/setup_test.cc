// The setup panel reaches every key of the experiment file: each key a shipped experiment holds
// has a field; the more settings show a file's values, write only what was changed, grey what
// does not apply (and a greyed one writes nothing), and a bad value is named by the file's key.
#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QSettings>
#include <QSpinBox>
#include <QTemporaryDir>
#include <QtTest/QtTest>
#include <set>

#include "app/workbench/main_window.h"
#include "app/workbench/setup_panel.h"
#include "base/text_file.h"
#include "runtime/experiment_keys.h"

using robian::MainWindow;

namespace {

// Every leaf key path of a document ("learning.replay.eta"), lists being leaves.
void leaves(const nlohmann::json& j, const std::string& at, std::set<std::string>& out) {
  if (!j.is_object()) {
    out.insert(at);
    return;
  }
  for (const auto& [key, value] : j.items()) leaves(value, at.empty() ? key : at + "." + key, out);
}

}  // namespace

class SetupTest : public QObject {
  Q_OBJECT

  QTemporaryDir settings_;

 private slots:
  void initTestCase() {
    QVERIFY(settings_.isValid());
    QSettings::setPath(QSettings::NativeFormat, QSettings::UserScope, settings_.path());
  }

  // Each key of the shipped experiments has a field (the learner's eta and W_T are the live
  // panel's); the header and comments are not settings.
  void everyKeyOfTheShippedExperimentsHasAField() {
    for (const char* name : {"paper.json", "paper-small.json", "improved.json", "improved-online.json",
                             "improved-small.json", "improved-small-online.json", "realtime-1khz.json"}) {
      const auto c = robian::load_experiment(std::string(ROBIAN_RESOURCES "/experiments/") + name);
      MainWindow w(c);
      w.setPromptOnClose(false);
      std::set<std::string> held;
      leaves(c.document, "", held);
      const std::vector<std::string> bound = w.setupPanel()->keys();
      std::set<std::string> fields(bound.begin(), bound.end());
      fields.insert({"learning.eta", "learning.window", "format", "version"});
      for (const std::string& key : held) {
        if (key == "comment" || key.ends_with(".comment")) continue;
        // A key of a bound object (learning.learn.bias under learning.learn) is held by it.
        bool found = fields.count(key) > 0;
        for (std::string at = key; !found && at.find('.') != std::string::npos;)
          found = fields.count(at = at.substr(0, at.rfind('.'))) > 0;
        QVERIFY2(found, qPrintable(QString("%1: %2 has no field").arg(name, key.c_str())));
      }
    }
  }

  // Every key of the key table (runtime/experiment_keys.h) has a field, and a number's field
  // has the table's range: the reader's.
  void everyKeyOfTheTableHasAFieldWithItsRange() {
    const auto c = robian::load_experiment(ROBIAN_RESOURCES "/experiments/biped.json");
    MainWindow w(c);
    w.setPromptOnClose(false);
    const std::vector<std::string> bound = w.setupPanel()->keys();
    std::set<std::string> fields(bound.begin(), bound.end());
    fields.insert({"learning.eta", "learning.window"});  // the live learning panel's
    for (const robian::ExperimentKey& k : robian::experiment_keys()) {
      if (k.kind == robian::KeyKind::kObject) continue;
      bool found = false;
      for (std::string at(k.path); !found; at = at.substr(0, at.rfind('.'))) {
        found = fields.count(at) > 0;
        if (at.find('.') == std::string::npos) break;
      }
      QVERIFY2(found, qPrintable(QString("%1 has no field").arg(std::string(k.path).c_str())));
    }
    auto& e = w.setup();
    const robian::ExperimentKey* revert = robian::find_experiment_key("learning.guard.revert_above");
    QCOMPARE(e.guardRevert->maximum(), revert->hi);
    QVERIFY(e.guardRevert->minimum() > revert->lo);  // ]0, ...]: the first value above 0 it shows
    QCOMPARE(e.maxWindow->maximum(),
             static_cast<int>(robian::find_experiment_key("learning.max_window")->hi));
  }

  // A key added to the table alone (learning.guard.trip_floor_N) has its field in the more
  // settings: it shows the file's value, writes a change, and Apply reaches the controller.
  void aKeyAddedToTheTableHasItsField() {
    const auto c = robian::load_experiment(ROBIAN_RESOURCES "/experiments/biped.json");
    MainWindow w(c);
    w.setPromptOnClose(false);
    auto& e = w.setup();
    auto* floor = qobject_cast<QDoubleSpinBox*>(e.byKey.at("learning.guard.trip_floor_N"));
    QVERIFY(floor);
    QCOMPARE(floor->value(), 0.5);
    QCOMPARE(floor->maximum(), robian::find_experiment_key("learning.guard.trip_floor_N")->hi);
    QCOMPARE(floor->suffix(), QString(" N"));
    floor->setValue(2.0);
    const robian::Settings changes = w.setupPanel()->changes();
    QCOMPARE(changes.size(), std::size_t{1});
    QCOMPARE(changes[0].first, std::string("learning.guard.trip_floor_N"));
    QCOMPARE(w.applySetup(), QString());
    QCOMPARE(w.model().config().controller.trip_floor_N, 2.0);
    QCOMPARE(w.model().config().document["learning"]["guard"]["trip_floor_N"], nlohmann::json(2.0));
  }

  // The steering push file (steer_pushes): empty is the push file's kind, a file is its own, a
  // bad one is refused by its key and changes nothing.
  void theSteeringPushFileIsSetAndCleared() {
    const auto c = robian::load_experiment(ROBIAN_RESOURCES "/experiments/improved.json");
    MainWindow w(c);
    w.setPromptOnClose(false);
    auto& e = w.setup();
    QVERIFY(e.steerPushes->text().isEmpty());
    e.steerPushes->setText(ROBIAN_RESOURCES "/pushes/biped-toppling.json");
    QCOMPARE(w.applySetup(), QString());
    QVERIFY(w.model().config().steer_pushes.has_value());
    QCOMPARE(w.model().config().steer_pushes->phases.size(), std::size_t{2});
    QCOMPARE(e.steerPushes->text(), QString(ROBIAN_RESOURCES "/pushes/biped-toppling.json"));
    e.steerPushes->setText("no-such-schedule.json");
    QVERIFY(w.applySetup().contains("steer_pushes (no-such-schedule.json)"));
    QVERIFY(w.model().config().steer_pushes.has_value());  // the applied one, still
    e.steerPushes->clear();
    QCOMPARE(w.applySetup(), QString());
    QVERIFY(!w.model().config().steer_pushes.has_value());
  }

  // The more settings show the file's values, and write only the ones changed; greyed ones write
  // nothing; the new values reach the applied experiment.
  void theMoreSettingsShowWriteAndGrey() {
    const auto c = robian::load_experiment(ROBIAN_RESOURCES "/experiments/improved.json");
    MainWindow w(c);
    w.setPromptOnClose(false);
    auto& e = w.setup();
    QVERIFY(e.moreBox->isHidden());
    e.more->click();
    QVERIFY(!e.moreBox->isHidden());
    auto* replayEta = qobject_cast<QDoubleSpinBox*>(e.byKey.at("learning.replay.eta"));
    auto* batch = qobject_cast<QSpinBox*>(e.byKey.at("learning.replay.batch"));
    auto* episode = qobject_cast<QDoubleSpinBox*>(e.byKey.at("learning.replay.episode_s"));
    QVERIFY(replayEta && batch && episode);
    QCOMPARE(replayEta->value(), c.controller.replay->eta);
    QCOMPARE(batch->value(), c.controller.replay->batch);
    QCOMPARE(episode->value(), c.controller.replay->episode_steps * c.schedule.propagation_period_s());
    QVERIFY(w.setupPanel()->changes().empty());  // nothing touched, nothing written
    batch->setValue(batch->value() + 2);
    auto* saturations = qobject_cast<QLineEdit*>(e.byKey.at("reflex.saturations_N"));
    saturations->setText("[5, 12.5]");
    auto* compare = qobject_cast<QComboBox*>(e.byKey.at("error.compare_with"));
    compare->setCurrentText("sensitivity");
    QCOMPARE(w.setupPanel()->changes().size(), std::size_t{3});
    QCOMPARE(w.applySetup(), QString());
    QCOMPARE(w.model().config().controller.replay->batch, c.controller.replay->batch + 2);
    QCOMPARE(w.model().config().reflex.saturations_N, (std::vector<double>{5, 12.5}));
    QVERIFY(w.model().config().compare_mode == robian::ErrorMode::kSensitivity);
    // Saved, the file holds them, and runs as applied.
    const QString path = settings_.path() + "/more.json";
    QCOMPARE(w.saveExperimentTo(path), QString());
    const auto saved = robian::load_experiment(path.toStdString());
    QCOMPARE(saved.controller.replay->batch, c.controller.replay->batch + 2);
    QCOMPARE(saved.document["reflex"]["saturations_N"], nlohmann::json({5, 12.5}));

    // Replay off: its settings greyed, and a change made to one before writes nothing.
    batch->setValue(batch->value() + 1);
    e.replay->setChecked(false);
    QVERIFY(!batch->isEnabled());
    const robian::Settings changes = w.setupPanel()->changes();
    QCOMPARE(changes.size(), std::size_t{1});
    QCOMPARE(changes[0].first, std::string("learning.replay.enabled"));
    // The paper's mode uses no loop model: its errors are greyed.
    e.errorMode->setCurrentText("paper");
    e.forceInput->setCurrentText("measured");
    QVERIFY(!e.byKey.at("error.model.mass_scale")->isEnabled());
    QVERIFY(e.byKey.at("reflex.memory_s")->isEnabled());
    e.errorMode->setCurrentText("sensitivity");
    QVERIFY(e.byKey.at("error.model.mass_scale")->isEnabled());
  }

  // A bad value is refused by the file's checks, naming the key, and nothing changes.
  void aBadMoreSettingIsNamedAndChangesNothing() {
    const auto c = robian::load_experiment(ROBIAN_RESOURCES "/experiments/improved.json");
    MainWindow w(c);
    w.setPromptOnClose(false);
    auto& e = w.setup();
    auto* saturations = qobject_cast<QLineEdit*>(e.byKey.at("reflex.saturations_N"));
    saturations->setText("[5, x");  // not JSON: the reader sees the text
    QString error = w.applySetup();
    QVERIFY2(error.contains("reflex.saturations_N"), qPrintable(error));
    saturations->setText("[5, -1]");
    error = w.applySetup();
    QVERIFY2(error.contains("reflex.saturations_N[1]"), qPrintable(error));
    QCOMPARE(w.model().config().reflex.saturations_N, c.reflex.saturations_N);  // unchanged
    saturations->setText(QString::fromStdString(nlohmann::json(c.reflex.saturations_N).dump()));
    // Replay's warm-up must be shorter than its episode: the file's rule, named.
    qobject_cast<QDoubleSpinBox*>(e.byKey.at("learning.replay.warmup_s"))->setValue(5.0);
    error = w.applySetup();
    QVERIFY2(error.contains("learning.replay.warmup_s"), qPrintable(error));
    QVERIFY(w.model().config().controller.replay->warmup_steps == c.controller.replay->warmup_steps);
    // With the warm-up back, the learner told to leave its biases alone: all three kinds written.
    qobject_cast<QDoubleSpinBox*>(e.byKey.at("learning.replay.warmup_s"))
        ->setValue(c.controller.replay->warmup_steps * c.schedule.propagation_period_s());
    for (QCheckBox* b : e.byKey.at("learning.learn")->findChildren<QCheckBox*>())
      if (b->text() == "biases") b->setChecked(false);
    QCOMPARE(w.applySetup(), QString());
    QVERIFY(!w.model().config().controller.learner.learn_bias);
    QVERIFY(w.model().config().controller.learner.learn_weights &&
            w.model().config().controller.learner.learn_tau);
  }
};

QTEST_MAIN(SetupTest)
#include "setup_test.moc"
