#include "app/workbench/export_dialog.h"

#include <QComboBox>
#include <QDialogButtonBox>
#include <QFileDialog>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QLineEdit>
#include <QPushButton>
#include <QSpinBox>

#include "widgets/plot_export.h"

namespace robian {

ExportDialog::ExportDialog(const QStringList& plots, const QString& current, QWidget* parent)
    : QDialog(parent) {
  setWindowTitle("Export plot");
  auto* form = new QFormLayout(this);
  plot_ = new QComboBox;
  plot_->addItems(plots);
  plot_->setCurrentText(current);
  form->addRow("plot", plot_);
  path_ = new QLineEdit("plot.png");
  path_->setToolTip(
      "The suffix picks the format: .png .jpg .bmp (pixels), .pdf .svg (vectors), .csv (a scope's "
      "shown range)");
  auto* browse = new QPushButton("...");
  connect(browse, &QPushButton::clicked, this, [this] {
    const QString chosen = QFileDialog::getSaveFileName(
        this, "Export plot", path_->text(), exportFormatsFilter() + ";;CSV of the shown range (*.csv)");
    if (!chosen.isEmpty()) path_->setText(chosen);
  });
  auto* file = new QHBoxLayout;
  file->addWidget(path_, 1);
  file->addWidget(browse);
  form->addRow("file", file);
  auto side = [](int value) {
    auto* b = new QSpinBox;
    b->setRange(kMinExportPixels, kMaxExportPixels);
    b->setSuffix(" px");
    b->setValue(value);
    return b;
  };
  width_ = side(1200);
  height_ = side(700);
  auto* size = new QHBoxLayout;
  size->addWidget(width_);
  size->addWidget(height_);
  form->addRow("width, height", size);
  auto* buttons = new QDialogButtonBox(QDialogButtonBox::Save | QDialogButtonBox::Cancel);
  connect(buttons, &QDialogButtonBox::accepted, this, &QDialog::accept);
  connect(buttons, &QDialogButtonBox::rejected, this, &QDialog::reject);
  form->addRow(buttons);
}

QString ExportDialog::plot() const { return plot_->currentText(); }
QString ExportDialog::path() const { return path_->text(); }
QSize ExportDialog::size() const { return {width_->value(), height_->value()}; }

}  // namespace robian
