// The robot's board as the plant of a run: how robian run (--plant link) and the workbench's
// plant chooser both make it, from the experiment and the operator's address, key and policy.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <string>

#include "plant/link/link_plant.h"
#include "runtime/experiment_config.h"

namespace robian {

using PlantFactory = std::function<std::unique_ptr<Plant>()>;

struct BoardChoice {
  std::string address;             // "host:port"
  std::filesystem::path key_file;  // empty: no authentication
  // By default a burst of loss or a stall may hold the board and the run goes on; a safe stop
  // needs an operator unless the policy says the run is unattended.
  RearmPolicy rearm = RearmPolicy::kAfterHold;
  double connect_timeout_s = 5.0;
  // The board applies the experiment's pushes (robian-board --client-pushes); connecting to a
  // board that does not take them fails.
  bool client_pushes = false;
};

// Checks the address and reads the key now (throws std::invalid_argument or std::runtime_error
// naming them); the factory connects when it is called, once per run, and throws what
// LinkPlant::connect throws. Commands go at the experiment's propagation period.
PlantFactory board_plant_factory(const ExperimentConfig& config, const BoardChoice& board);

}  // namespace robian
