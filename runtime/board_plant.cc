#include "runtime/board_plant.h"

#include <stdexcept>

namespace robian {

PlantFactory board_plant_factory(const ExperimentConfig& config, const BoardChoice& board) {
  LinkOptions link;
  link.board = Endpoint::parse(board.address);
  if (!board.key_file.empty()) link.key = link::load_key(board.key_file);
  link.command_period_s = config.schedule.propagation_period_s();
  link.rearm = board.rearm;
  link.connect_timeout_s = board.connect_timeout_s;
  link.pushes = board.client_pushes;
  return [link, pushes = board.client_pushes]() -> std::unique_ptr<Plant> {
    auto plant = std::make_unique<LinkPlant>(link);
    plant->connect();
    if (pushes && !plant->takes_pushes())
      throw std::runtime_error(
          link.board.to_string() +
          ": the board does not take the client's pushes (robian-board --client-pushes)");
    return plant;
  };
}

}  // namespace robian
