#include "app/workbench/timing_panel.h"

#include <QDoubleSpinBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QStringList>
#include <QTableWidget>
#include <QVBoxLayout>

#include "widgets/timing_lanes.h"

namespace robian {

TimingPanel::TimingPanel(QWidget* parent) : QWidget(parent) {
  auto* layout = new QVBoxLayout(this);
  lanes_ = new TimingLanes;
  auto* bar = new QHBoxLayout;
  bar->addWidget(new QLabel("Task activity (Fig. 9, 11), red = overrun or late; window"));
  auto* window = new QDoubleSpinBox;
  window->setRange(1.0, 2000.0);
  window->setValue(250.0);
  window->setSuffix(" ms");
  window->setToolTip(
      "Shorter windows show the tasks' durations (microseconds here, milliseconds in the paper)");
  connect(window, qOverload<double>(&QDoubleSpinBox::valueChanged), this,
          [this](double ms) { lanes_->setWindowSeconds(ms * 1e-3); });
  bar->addWidget(window);
  bar->addStretch(1);
  layout->addLayout(bar);
  layout->addWidget(lanes_, 2);
  table_ = new QTableWidget(static_cast<int>(Task::kCount), 6);
  table_->setHorizontalHeaderLabels({"task", "count", "mean (us)", "p99 (us)", "max (us)", "late"});
  table_->verticalHeader()->hide();
  table_->horizontalHeader()->setSectionResizeMode(QHeaderView::Stretch);
  table_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  for (int t = 0; t < static_cast<int>(Task::kCount); ++t) {
    table_->setItem(t, 0, new QTableWidgetItem(QString::fromUtf8(to_string(static_cast<Task>(t)).data())));
    for (int c = 1; c < 6; ++c) table_->setItem(t, c, new QTableWidgetItem);
  }
  layout->addWidget(new QLabel("Fig. 10, live"));
  layout->addWidget(table_, 1);
}

void TimingPanel::append(const TaskEvent& e) { lanes_->append(e); }

void TimingPanel::refresh() { lanes_->update(); }

void TimingPanel::showSummary(const TimingSummary& summary) {
  for (int t = 0; t < static_cast<int>(Task::kCount); ++t) {
    const DurationStats& d = summary.duration[t];
    const QStringList cells = {QString::number(d.count()), QString::number(1e6 * d.mean(), 'f', 2),
                               QString::number(1e6 * d.percentile(0.99), 'f', 2),
                               QString::number(1e6 * d.max(), 'f', 2),
                               QString::number(summary.overruns[t] + summary.deadline_misses[t])};
    for (int c = 0; c < cells.size(); ++c) table_->item(t, c + 1)->setText(cells[c]);
  }
}

}  // namespace robian
