// The exit status of a command-line parse error, for every tool (docs/cli.md): CLI11 prints the
// message; 0 for --help, 1 for a bad value (a validator or a conversion refused it), 2 for any
// other usage problem (an unknown or missing option, options that exclude each other).
#pragma once

#include <CLI/CLI.hpp>

namespace robian::cli {

inline int exit_status(const CLI::App& app, const CLI::ParseError& e) {
  if (app.exit(e) == 0) return 0;
  const bool bad_value = dynamic_cast<const CLI::ValidationError*>(&e) != nullptr ||
                         dynamic_cast<const CLI::ConversionError*>(&e) != nullptr;
  return bad_value ? 1 : 2;
}

}  // namespace robian::cli
