// Spin boxes and combo boxes that a scrolling wheel passes over keep their values: a value changes
// under the wheel only once the user has clicked or tabbed into its box. Scrolling the workbench's
// panel used to change the learning step live and switch the activation (issue 27).
#pragma once

#include <QObject>
#include <QWidget>

namespace robian {

class WheelGuard : public QObject {
  Q_OBJECT

 public:
  // Guards every spin box and combo box under `root` (there now), with `root` as its parent.
  static void install(QWidget* root);

 protected:
  bool eventFilter(QObject* watched, QEvent* event) override;

 private:
  using QObject::QObject;
};

}  // namespace robian
