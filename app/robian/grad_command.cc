// robian grad --network NET.json --trajectory TRAJ.csv --window W
//
// Replays TRAJ through NET from its stored state and prints, as JSON, the window's cost and
// the gradient of one TDBPTT learning iteration over the last W rows.
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "app/robian/commands.h"
#include "engine/network_file.h"
#include "engine/trajectory.h"

namespace robian::cli {
namespace {

struct GradOptions {
  std::string network;
  std::string trajectory;
  int window = 0;
};

nlohmann::json to_json(const Eigen::Ref<const Eigen::VectorXd>& v) {
  auto a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

int run_grad(const GradOptions& options) {
  const NetworkDocument doc = load_network(options.network);
  const Topology& t = doc.spec.topology;
  const Trajectory trajectory = load_trajectory_csv(options.trajectory, t.inputs, t.outputs);
  if (options.window > trajectory.steps()) {
    std::cerr << "robian grad: --window " << options.window << " exceeds the " << trajectory.steps()
              << " rows of " << options.trajectory << "\n";
    return 2;
  }
  const Eigen::VectorXd state = doc.state.value_or(Eigen::VectorXd::Zero(doc.spec.size()));
  const WindowGradient g = window_gradient(doc.spec, doc.parameters, state, trajectory, options.window);

  nlohmann::ordered_json out;
  out["loss"] = g.loss;
  auto weights = nlohmann::json::array();
  const auto w = g.gradient.weights();
  for (int i = 0; i < w.rows(); ++i) weights.push_back(to_json(w.row(i).transpose()));
  out["grad"]["weights"] = std::move(weights);
  out["grad"]["bias"] = to_json(g.gradient.bias());
  out["grad"]["tau"] = to_json(g.gradient.tau());
  std::cout << out.dump() << "\n";
  return 0;
}

}  // namespace

Runner add_grad_command(CLI::App& app) {
  auto options = std::make_shared<GradOptions>();
  CLI::App* grad = app.add_subcommand(
      "grad", "Print the loss and TDBPTT gradient over the last W rows of a trajectory, as JSON");
  grad->add_option("--network", options->network, "network file (robian-ctrnn JSON)")
      ->required()
      ->check(CLI::ExistingFile);
  grad->add_option("--trajectory", options->trajectory, "CSV with columns in_0.., e_0..")
      ->required()
      ->check(CLI::ExistingFile);
  grad->add_option("--window", options->window, "window width W_T (rows back-propagated through)")
      ->required()
      ->check(CLI::PositiveNumber);
  return [grad, options]() -> int {
    if (!grad->parsed()) return -1;
    return run_grad(*options);
  };
}

}  // namespace robian::cli
