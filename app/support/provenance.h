// What every report and network file a tool writes says of where it came from
// (docs/experiment.md, "Provenance"): the tool and its version, the time, and for a network the
// experiment it learned in, inline, with its seed.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string_view>

#include "engine/network_file.h"

namespace robian::app {

// {"created_by": "robian 0.1.0 (commit ...)", "created_at": "2026-12-24T05:40:12Z"} (UTC).
nlohmann::json created(std::string_view tool);

// The network's metadata gets created(tool)'s keys.
void stamp(NetworkDocument& network, std::string_view tool);
// ... and "experiment" (an experiment document, inline) and "seed".
void stamp(NetworkDocument& network, std::string_view tool, const nlohmann::json& experiment,
           std::uint64_t seed);

}  // namespace robian::app
