// robian-board: an emulator of the robot's server board (docs/link-protocol.md). Runs the ODE
// torso in real time and serves one client at a time over UDP, with the watchdog.
//
//   robian-board --port 9000 [--address 127.0.0.1] [--key FILE] [--hold 0.05] [--stop 0.5]
//                [--plant FILE] [--pushes FILE | --client-pushes] [--realtime]
#include <sched.h>
#include <sys/mman.h>

#include <CLI/CLI.hpp>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>

#include "app/cli_status.h"
#include "app/support/install_paths.h"
#include "base/format.h"
#include "plant/link/board_server.h"

namespace {
std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"robian-board: an emulator of the ROBIAN server board, over UDP"};
  int port = 0;
  std::string address = "127.0.0.1", key_file, plant_file, pushes_file;
  robian::BoardOptions options;
  app.set_version_flag("--version", robian::app::version_line("robian-board"));
  // Port 0 lets the kernel choose a free one, named in the "serving on" line: scripts and tests
  // that start boards side by side then never draw the same port.
  app.add_option("--port", port, "UDP port to serve on (0: any free port, printed when serving)")
      ->required()
      ->check(CLI::Range(0, 65535));
  app.add_option("--address", address, "address to bind (loopback by default)")->capture_default_str();
  app.add_option("--key", key_file,
                 "pre-shared key file (64 hexadecimal digits): authenticate every datagram");
  app.add_option("--hold", options.watchdog_hold_s, "no valid command this long: HOLD (s)")
      ->capture_default_str();
  app.add_option("--stop", options.watchdog_stop_s, "no valid command this long: safe stop (s)")
      ->capture_default_str();
  app.add_option("--plant", plant_file,
                 "the simulated plant: a robian-torso file (the trunk bolted down) or a robian-biped file "
                 "(the whole robot standing); default: plant/robian-torso.json of the resources");
  auto* own =
      app.add_option("--pushes", pushes_file, "a push schedule the emulated people apply to the trunk");
  app.add_flag("--client-pushes", options.client_pushes,
               "apply the pushes the session's client sends (an experiment's own schedule: robian run "
               "--board-pushes)")
      ->excludes(own);
  bool realtime = false;
  app.add_flag(
      "--realtime", realtime,
      "run the board's loop at SCHED_FIFO priority 85 with its memory locked, as a board with a CPU of "
      "its own (a warning if refused)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return robian::cli::exit_status(app, e);
  }
  try {
    options.bind = robian::Endpoint::parse(address + ":" + std::to_string(port), 0);
    if (!key_file.empty()) options.key = robian::link::load_key(key_file);
    // The ranges a hello_ack may carry (docs/link-protocol.md): a client refuses any other.
    if (!(options.watchdog_hold_s >= 1e-4 && options.watchdog_hold_s <= 60))
      throw std::invalid_argument(
          robian::cat("--hold ", options.watchdog_hold_s, ": must lie in [1e-4, 60] s"));
    if (!(options.watchdog_stop_s >= options.watchdog_hold_s && options.watchdog_stop_s <= 600))
      throw std::invalid_argument(
          robian::cat("--stop ", options.watchdog_stop_s, ": must lie in [--hold, 600] s"));
    if (plant_file.empty()) plant_file = robian::app::resource("plant/robian-torso.json").string();
    if (!pushes_file.empty()) options.pushes = robian::load_push_schedule(pushes_file);
    robian::BoardServer server(robian::load_plant_config(plant_file), options);
    // The emulator stands in for a board with a processor of its own: on a shared machine the
    // rest of the load must not stall its 1 kHz loop (the priority of the simulated torso's own
    // clock thread in robian run --realtime).
    std::string priority;
    if (realtime) {
      sched_param param{};
      param.sched_priority = 85;
      if (sched_setscheduler(0, SCHED_FIFO, &param) != 0)
        std::fprintf(stderr,
                     "robian-board: --realtime: SCHED_FIFO refused (%s); running at normal priority\n",
                     std::strerror(errno));
      else
        priority = ", SCHED_FIFO 85";
      if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
        std::fprintf(stderr, "robian-board: --realtime: mlockall refused (%s); memory may page\n",
                     std::strerror(errno));
    }
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    std::printf("robian-board: serving on %s%s, watchdog hold %.3g s, stop %.3g s%s%s\n",
                server.endpoint().to_string().c_str(), options.key ? " (authenticated)" : "",
                options.watchdog_hold_s, options.watchdog_stop_s,
                options.client_pushes ? ", pushes from the client" : "", priority.c_str());
    std::fflush(stdout);
    server.run(g_stop);
    std::printf("robian-board: %s\n", server.summary().c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "robian-board: %s\n", e.what());
    return 1;
  }
  return 0;
}
