// Subcommands of the headless `robian` tool. Each registers its options on the CLI11 app and
// runs from the parsed values; errors are reported on stderr with a non-zero exit status.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace robian::cli {

// Adds a subcommand to app; the returned function runs it once parsing has succeeded.
using Runner = std::function<int()>;
Runner add_grad_command(CLI::App& app);
Runner add_init_command(CLI::App& app);
Runner add_run_command(CLI::App& app);
Runner add_settings_command(CLI::App& app);
Runner add_sweep_command(CLI::App& app);

// A seed option's check: a plain whole number of at most 2^53 (what the experiment file
// takes), so that "-1" or "18446744073709551616" is an error rather than wrapped to 2^64 - 1.
inline const CLI::Validator kSeed(
    [](std::string& text) -> std::string {
      if (text.empty() || text.size() > 16 || text.find_first_not_of("0123456789") != std::string::npos)
        return "a seed is a whole number from 0 to 2^53";
      if (std::stoull(text) > (1ull << 53)) return "a seed is a whole number from 0 to 2^53";
      return {};
    },
    "SEED");

}  // namespace robian::cli
