// robian: the headless ROBIAN Workbench tool (see README.md and docs/cli.md).
#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <exception>
#include <iostream>
#include <vector>

#include "app/cli_status.h"
#include "app/robian/commands.h"
#include "app/support/install_paths.h"

int main(int argc, char** argv) {
  // A file size limit (ulimit -f) makes a write fail with EFBIG, an error naming the file like a
  // full disk's, instead of SIGXFSZ's core dump.
  std::signal(SIGXFSZ, SIG_IGN);
  CLI::App app{"robian: headless CTRNN / TDBPTT engine of the ROBIAN Workbench"};
  app.set_version_flag("--version", robian::app::version_line("robian"));
  app.require_subcommand(1);
  std::vector<robian::cli::Runner> commands{
      robian::cli::add_init_command(app), robian::cli::add_grad_command(app),
      robian::cli::add_run_command(app), robian::cli::add_settings_command(app),
      robian::cli::add_sweep_command(app)};
  // CLI11 would only say "a subcommand is required" for a mistyped one: name it.
  if (argc > 1 && argv[1][0] != '-' &&
      app.get_subcommands([&](const CLI::App* s) { return s->get_name() == argv[1]; }).empty()) {
    std::cerr << "robian: unknown command \"" << argv[1] << "\"; run robian --help for the list\n";
    return 2;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return robian::cli::exit_status(app, e);
  }
  int status = 0;
  try {
    for (const auto& run : commands)
      if (status = run(); status >= 0) break;
  } catch (const std::exception& e) {
    std::cerr << "robian: " << e.what() << "\n";
    return 1;
  }
  // What was printed must have reached its destination (a closed pipe, a full disk, /dev/full).
  std::cout.flush();
  if (std::fflush(stdout) != 0 || std::ferror(stdout) || !std::cout) {
    std::cerr << "robian: standard output: write error (output lost)\n";
    return 1;
  }
  return status < 0 ? 0 : status;
}
