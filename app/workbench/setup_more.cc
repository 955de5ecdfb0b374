// The setup panel's "More settings": every key of the experiment file the panel's main fields do
// not hold, one editor each, built from the key table (runtime/experiment_keys.h: path, label,
// kind, range, and the value a config has there, in the file's units), so that a key and its
// editor cannot part and a key added to the table has its field.
#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QSpinBox>
#include <algorithm>
#include <cmath>

#include "app/workbench/setup_panel.h"
#include "runtime/experiment_keys.h"

namespace robian {
namespace {

// Keys the more settings leave to another field: the learning panel's live ones, and the
// objects (their keys have fields of their own; learning.learn's three go together).
bool has_own_field(const ExperimentKey& k) {
  return k.path == "learning.eta" || k.path == "learning.window" || k.kind == KeyKind::kObject ||
         k.kind == KeyKind::kChoice;
}

}  // namespace

void SetupPanel::buildMoreSettings(QWidget* box) {
  Editors& e = editors_;
  auto* form = new QFormLayout(box);
  form->setContentsMargins(0, 0, 0, 0);
  // The compared mode: none, or another mode run beside the primary one (error.compare_with).
  auto* compare = new QComboBox;
  compare->addItems({"none", "paper", "sensitivity", "closed_loop"});
  compare->setToolTip("error.compare_with: another error mode run after the primary one, for the report");
  form->addRow("compare with", compare);
  e.byKey["error.compare_with"] = compare;
  bind("error.compare_with", [compare] {
    return compare->currentText() == "none" ? nlohmann::json(nullptr)
                                            : nlohmann::json(compare->currentText().toStdString());
  });
  fields_.back().editor = compare;
  fields_.back().show = [compare](const ExperimentConfig& c) {
    compare->setCurrentText(c.compare_mode ? QString::fromUtf8(to_string(*c.compare_mode).data()) : "none");
  };
  // What the learner learns (learning.learn: all three, or none of the key).
  auto* weights = new QCheckBox("weights");
  auto* bias = new QCheckBox("biases");
  auto* tau = new QCheckBox("T_j");
  auto* kinds = new QHBoxLayout;
  for (QCheckBox* b : {weights, bias, tau}) kinds->addWidget(b);
  auto* kindsBox = new QWidget;
  kindsBox->setLayout(kinds);
  kinds->setContentsMargins(0, 0, 0, 0);
  kindsBox->setToolTip("learning.learn: which parameters the gradient changes (§3.2 learns all three)");
  form->addRow("learning: learns", kindsBox);
  e.byKey["learning.learn"] = kindsBox;
  bind("learning.learn", [weights, bias, tau] {
    return nlohmann::json{
        {"weights", weights->isChecked()}, {"bias", bias->isChecked()}, {"tau", tau->isChecked()}};
  });
  fields_.back().editor = kindsBox;
  fields_.back().show = [weights, bias, tau](const ExperimentConfig& c) {
    weights->setChecked(c.controller.learner.learn_weights);
    bias->setChecked(c.controller.learner.learn_bias);
    tau->setChecked(c.controller.learner.learn_tau);
  };

  const std::vector<std::string> bound = keys();
  auto is_bound = [&](std::string_view path) {
    for (const std::string& b : bound)
      if (path == b || (path.size() > b.size() && path.substr(0, b.size()) == b && path[b.size()] == '.'))
        return true;  // the key, or one inside a key bound whole (learning.learn.tau)
    return false;
  };
  for (const ExperimentKey& k : experiment_keys()) {
    if (has_own_field(k) || is_bound(k.path)) continue;
    QWidget* editor = nullptr;
    std::function<nlohmann::json()> read;
    std::function<void(const nlohmann::json&)> set;
    switch (k.kind) {
      case KeyKind::kObject:
      case KeyKind::kChoice:
        continue;  // has_own_field
      case KeyKind::kNumber: {
        auto* b = new QDoubleSpinBox;
        b->setDecimals(k.decimals);
        const double step = std::pow(10.0, -k.decimals);
        b->setRange(k.open_lo || k.lo_is_period ? std::max(k.lo, 0.0) + step : k.lo, k.hi);
        if (!k.unit.empty())
          b->setSuffix(QString(" %1").arg(QString::fromUtf8(k.unit.data(), k.unit.size())));
        read = [b] { return nlohmann::json(b->value()); };
        set = [b](const nlohmann::json& v) { b->setValue(v.get<double>()); };
        editor = b;
        break;
      }
      case KeyKind::kInteger: {
        auto* b = new QSpinBox;
        b->setRange(static_cast<int>(k.lo), static_cast<int>(k.hi));
        read = [b] { return nlohmann::json(b->value()); };
        set = [b](const nlohmann::json& v) { b->setValue(v.get<int>()); };
        editor = b;
        break;
      }
      case KeyKind::kBool: {
        auto* b = new QCheckBox;
        read = [b] { return nlohmann::json(b->isChecked()); };
        set = [b](const nlohmann::json& v) { b->setChecked(v.get<bool>()); };
        editor = b;
        break;
      }
      case KeyKind::kText: {
        auto* l = new QLineEdit;
        read = [l] { return nlohmann::json(l->text().toStdString()); };
        set = [l](const nlohmann::json& v) { l->setText(QString::fromStdString(v.get<std::string>())); };
        editor = l;
        break;
      }
      case KeyKind::kList: {
        // JSON as the file writes it; text that is not JSON goes to the file's reader as it is,
        // which names the key and says what it expects.
        auto* l = new QLineEdit;
        read = [l] {
          const std::string text = l->text().toStdString();
          nlohmann::json v = nlohmann::json::parse(text, nullptr, false);
          return v.is_discarded() ? nlohmann::json(text) : v;
        };
        set = [l](const nlohmann::json& v) { l->setText(QString::fromStdString(v.dump())); };
        editor = l;
        break;
      }
    }
    const QString path = QString::fromUtf8(k.path.data(), k.path.size());
    editor->setToolTip(QString("%1 (docs/settings.md)").arg(path));
    form->addRow(QString::fromUtf8(k.label.data(), k.label.size()), editor);
    const std::string key(k.path);
    e.byKey[key] = editor;
    bind(key, read);
    fields_.back().editor = editor;
    fields_.back().show = [set, &k](const ExperimentConfig& c) { set(key_value(k, c)); };
    editor->setProperty("applies", static_cast<int>(k.applies));
  }
}

void SetupPanel::greyMore(bool replay, bool loop_model) {
  for (const auto& [key, editor] : editors_.byKey) {
    const auto applies = static_cast<Applies>(editor->property("applies").toInt());
    editor->setEnabled(applies == Applies::kReplay      ? replay
                       : applies == Applies::kLoopModel ? loop_model
                                                        : true);
  }
}

}  // namespace robian
