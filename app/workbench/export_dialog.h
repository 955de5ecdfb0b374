// File > Export plot: which plot, the file (its suffix picks PNG, JPEG, BMP, PDF, SVG, or CSV of a
// scope's shown range) and the size in pixels. The main window does the export
// (MainWindow::exportPlotTo); this only asks.
#pragma once

#include <QDialog>
#include <QSize>
#include <QString>
#include <QStringList>

class QComboBox;
class QLineEdit;
class QSpinBox;

namespace robian {

class ExportDialog : public QDialog {
  Q_OBJECT

 public:
  ExportDialog(const QStringList& plots, const QString& current, QWidget* parent = nullptr);

  QString plot() const;
  QString path() const;
  QSize size() const;

 private:
  QComboBox* plot_ = nullptr;
  QLineEdit* path_ = nullptr;
  QSpinBox *width_ = nullptr, *height_ = nullptr;
};

}  // namespace robian
