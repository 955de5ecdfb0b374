// The workbench's references panel: the experiment's references on its steering schedule
// (none, the reflex, the oracle: what robian run compares the learned controller with),
// computed on a worker thread by run_references and shown as a table when done. It polls the
// job on a timer of its own, so the GUI thread never waits for it.
#pragma once

#include <QGroupBox>
#include <future>

#include "runtime/experiment.h"
#include "runtime/references.h"

class QLabel;
class QTimer;

namespace robian {

class ReferencesPanel : public QGroupBox {
  Q_OBJECT

 public:
  ReferencesPanel(const ExperimentConfig& config, QWidget* parent = nullptr);
  ~ReferencesPanel() override;

  // A new experiment to compute for (the setup changed), and whether its pushes are ours (the
  // simulated torso, or a board that takes its client's); a robot's are people's: no references.
  // A job under way keeps its own copy.
  void setExperiment(const ExperimentConfig& config, bool pushes_ours);
  void compute();
  bool pending() const { return job_.valid(); }
  QLabel* table() const { return table_; }

 signals:
  // A computation finished (not for a setup that changed meanwhile).
  void computed(const robian::References& references);

 private:
  void poll();

  ExperimentConfig config_;
  bool pushes_ours_ = true, stale_ = false;
  QLabel* table_ = nullptr;
  QTimer* timer_ = nullptr;
  std::future<References> job_;
};

}  // namespace robian
