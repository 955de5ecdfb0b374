#include "widgets/wheel_guard.h"

#include <QAbstractSpinBox>
#include <QComboBox>
#include <QEvent>

namespace robian {

void WheelGuard::install(QWidget* root) {
  auto* guard = new WheelGuard(root);
  auto guard_it = [guard](QWidget* w) {
    w->setFocusPolicy(Qt::StrongFocus);  // the wheel alone no longer gives it focus
    w->installEventFilter(guard);
  };
  for (QAbstractSpinBox* box : root->findChildren<QAbstractSpinBox*>()) guard_it(box);
  for (QComboBox* box : root->findChildren<QComboBox*>()) guard_it(box);
}

bool WheelGuard::eventFilter(QObject* watched, QEvent* event) {
  if (event->type() == QEvent::Wheel) {
    if (auto* w = qobject_cast<QWidget*>(watched); w != nullptr && !w->hasFocus()) {
      event->ignore();  // to the scroll area under it
      return true;
    }
  }
  return QObject::eventFilter(watched, event);
}

}  // namespace robian
