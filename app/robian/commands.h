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

}  // namespace robian::cli
