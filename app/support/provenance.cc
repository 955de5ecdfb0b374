#include "app/support/provenance.h"

#include <ctime>

#include "app/support/install_paths.h"

namespace robian::app {

nlohmann::json created(std::string_view tool) {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return {{"created_by", version_line(tool)}, {"created_at", stamp}};
}

void stamp(NetworkDocument& network, std::string_view tool) {
  const nlohmann::json made = created(tool);
  for (const auto& [key, value] : made.items()) network.metadata[key] = value.dump();
}

void stamp(NetworkDocument& network, std::string_view tool, const nlohmann::json& experiment,
           std::uint64_t seed) {
  stamp(network, tool);
  network.metadata["experiment"] = experiment.dump();
  network.metadata["seed"] = nlohmann::json(seed).dump();
}

}  // namespace robian::app
