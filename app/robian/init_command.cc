// robian init --out NET.json [--seed N] [--inputs 6 --hidden 5 --outputs 3] [...]
//
// Writes a freshly initialised network (Table III ranges by default) as a network file.
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "app/robian/commands.h"
#include "app/support/provenance.h"
#include "engine/network_file.h"

namespace robian::cli {
namespace {

struct InitOptions {
  std::string out;
  std::uint64_t seed = 1;
  NetworkSpec spec;
  std::string activation = "tanh";
  InitRanges ranges;
  bool force = false;
};

int run_init(InitOptions& o) {
  o.spec.activation = parse_activation(o.activation);
  if (std::filesystem::exists(o.out) && !o.force) {
    std::cerr << "robian init: " << o.out << " exists; pass --force to replace it\n";
    return 2;
  }
  NetworkDocument doc;
  doc.spec = o.spec;
  doc.parameters = initial_parameters(o.spec, o.ranges, o.seed);  // validates spec and ranges
  doc.metadata["seed"] = nlohmann::json(o.seed).dump();
  app::stamp(doc, "robian");
  doc.metadata["init"] = nlohmann::json{{"weight", {o.ranges.weight_min, o.ranges.weight_max}},
                                        {"bias", {o.ranges.bias_min, o.ranges.bias_max}},
                                        {"tau", {o.spec.dt, o.ranges.tau_max}}}
                             .dump();
  save_network(o.out, doc);
  std::cout << "wrote " << o.out << ": " << o.spec.topology.inputs << "-" << o.spec.topology.hidden << "-"
            << o.spec.topology.outputs << " " << o.activation << " network, seed " << o.seed << "\n";
  return 0;
}

}  // namespace

Runner add_init_command(CLI::App& app) {
  auto o = std::make_shared<InitOptions>();
  CLI::App* init =
      app.add_subcommand("init", "Write a freshly initialised network file (Table III by default)");
  init->add_option("--out", o->out, "network file to write")->required();
  init->add_option("--seed", o->seed, "random seed; the same seed gives the same network")
      ->check(kSeed)
      ->capture_default_str();
  init->add_option("--inputs", o->spec.topology.inputs, "input neurons")->capture_default_str();
  init->add_option("--hidden", o->spec.topology.hidden, "hidden neurons")->capture_default_str();
  init->add_option("--outputs", o->spec.topology.outputs, "output neurons")->capture_default_str();
  init->add_option("--activation", o->activation, "tanh or logistic")->capture_default_str();
  init->add_option("--dt", o->spec.dt, "propagation period in seconds")->capture_default_str();
  init->add_option("--weight-min", o->ranges.weight_min, "lower bound of initial weights")
      ->capture_default_str();
  init->add_option("--weight-max", o->ranges.weight_max, "upper bound of initial weights")
      ->capture_default_str();
  init->add_option("--bias-min", o->ranges.bias_min, "lower bound of initial biases")->capture_default_str();
  init->add_option("--bias-max", o->ranges.bias_max, "upper bound of initial biases")->capture_default_str();
  init->add_option("--tau-max", o->ranges.tau_max, "time constants are drawn from ]dt, tau-max]")
      ->capture_default_str();
  init->add_flag("--force", o->force, "replace an existing file");
  return [init, o]() -> int {
    if (!init->parsed()) return -1;
    return run_init(*o);
  };
}

}  // namespace robian::cli
