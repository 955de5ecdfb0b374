// Network files: a trained (or initial) CTRNN as JSON, format "robian-ctrnn" version 1.
// The format is specified in docs/network-format.md.
//
// Loading validates everything before it returns, so a caller never sees a half-loaded
// network: a bad file throws FileError naming the file and what is wrong. Saving writes a
// temporary file and renames it over the target, so a failed save never destroys the old file.
// Round trip is bit-exact (numbers are written in shortest round-trip form).
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include "base/file_error.h"
#include "engine/ctrnn.h"

namespace robian {

struct NetworkDocument {
  NetworkSpec spec;
  Parameters parameters;
  std::optional<Eigen::VectorXd> state;  // y of all n neurons, if stored
  // Every other top-level key, its value kept as JSON text ("seed" -> "42").
  std::map<std::string, std::string> metadata;
};

inline constexpr std::string_view kNetworkFormat = "robian-ctrnn";
inline constexpr int kNetworkFormatVersion = 1;

NetworkDocument load_network(const std::filesystem::path& path);
// source names the text in error messages (a path, "<stdin>", ...).
NetworkDocument parse_network(std::string_view text, const std::filesystem::path& source);

// Throws std::invalid_argument, naming `source` and both shapes, when the document's network is
// not of `expected`'s shape (topology, activation, dt): what a tool checks before it puts a
// loaded network into a running experiment.
void check_network_shape(const NetworkDocument& doc, const NetworkSpec& expected,
                         const std::filesystem::path& source);

// Throws std::invalid_argument if the document is inconsistent (it is validated first), and
// FileError if the file cannot be written.
void save_network(const std::filesystem::path& path, const NetworkDocument& doc);
std::string serialize_network(const NetworkDocument& doc);

}  // namespace robian
