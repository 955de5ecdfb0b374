// The board under a flood (issue 26, item 3; docs/link-protocol.md, "Floods").
//
// 1. The cost of reading one datagram, on this machine: a flood of 84-byte garbage into a socket,
//    read one at a time as the board did before (a poll, a recvfrom and a clock reading for each)
//    and in batches as it does now (recvmmsg of BoardServer::kBatch, one clock reading per batch),
//    each followed by the decoder's refusal. CPU time of the reading thread per datagram.
// 2. A running session under a flood: robian-board's server on a thread, a LinkPlant client
//    commanding it at 1 kHz, and a flooder sending hellos, garbage and empty datagrams at --rate a
//    second for --seconds. Prints the share of the client's commands the board applied, the
//    board's state throughout, and its thread's CPU time per datagram.
//
// Run it alone, and beside `stress-ng --cpu 2` for a loaded machine (the target: at 200,000 a
// second the session stays running and applies >= 95 % of its commands).
//
//   build/bench/link_flood_bench [--rate 200000] [--seconds 3]
#include <poll.h>
#include <pthread.h>
#include <sys/socket.h>
#include <time.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <thread>

#include "base/monotonic_clock.h"
#include "plant/link/board_server.h"
#include "plant/link/link_plant.h"

using namespace robian;
using namespace std::chrono_literals;

namespace {

double thread_cpu_s(pthread_t thread) {
  clockid_t id;
  if (pthread_getcpuclockid(thread, &id) != 0) return 0;
  timespec t{};
  clock_gettime(id, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// Sends `per_second` datagrams a second to `to` until `stop`: hellos (half with a made-up
// cookie), random bytes and empty datagrams, in turn.
void flood(const Endpoint& to, double per_second, const std::atomic<bool>& stop, std::uint64_t& sent) {
  UdpSocket socket(Endpoint{0x7F000001, 0});
  std::mt19937 rng(7);
  std::uint8_t garbage[84], hello[link::kMaxDatagram];
  const auto start = std::chrono::steady_clock::now();
  for (std::uint64_t i = 0; !stop.load(std::memory_order_relaxed); ++i) {
    while (std::chrono::steady_clock::now() < start + std::chrono::nanoseconds(static_cast<std::int64_t>(
                                                          static_cast<double>(i) * 1e9 / per_second))) {
      if (stop.load(std::memory_order_relaxed)) return;
    }
    if (i % 3 == 0) {
      link::Hello h;
      h.client_id = static_cast<std::uint32_t>(i + 1000);
      h.cookie = i % 2 ? rng() : 0;
      socket.send_to(to, {hello, link::encode({i + 1, h}, nullptr, hello)});
    } else if (i % 3 == 1) {
      for (auto& b : garbage) b = static_cast<std::uint8_t>(rng());
      socket.send_to(to, {garbage, sizeof garbage});
    } else {
      socket.send_to(to, {});
    }
    ++sent;
  }
}

void read_cost(bool batched) {
  UdpSocket socket(Endpoint{0x7F000001, 0});
  socket.set_receive_buffer(4 << 20);
  std::atomic<bool> stop{false};
  std::uint64_t sent = 0;
  std::thread flooder([&] { flood(socket.local(), 200000, stop, sent); });
  ReceiveBatch batch(BoardServer::kBatch, link::kMaxDatagram);
  std::uint8_t buffer[link::kMaxDatagram + 1];
  std::uint64_t read = 0;
  // As the board reads: every millisecond, all that is waiting. The socket's descriptor is
  // private, so the one-at-a-time read is a batch of one after a poll (the system calls the board
  // made before: a poll, a recvfrom, a clock reading per datagram).
  ReceiveBatch one(1, link::kMaxDatagram);
  const double until = monotonic_s() + 1.5;
  double cpu = 0;
  while (monotonic_s() < until) {
    std::this_thread::sleep_for(1ms);
    const double cpu0 = thread_cpu_s(pthread_self());
    link::Message m;
    if (batched) {
      for (std::size_t n, step = 0; step < 1024 && (n = socket.receive(batch, 0)) != 0;
           read += n, step += n) {
        (void)monotonic_s();
        for (std::size_t i = 0; i < n; ++i) (void)link::decode(batch.datagram(i), nullptr, m);
      }
    } else {
      for (int step = 0; step < 1024 && socket.receive(one, 1) != 0; ++read, ++step) {  // the board's budget
        (void)monotonic_s();
        std::memcpy(buffer, one.datagram(0).data(), one.datagram(0).size());
        (void)link::decode({buffer, one.datagram(0).size()}, nullptr, m);
      }
    }
    cpu += thread_cpu_s(pthread_self()) - cpu0;
  }
  stop = true;
  flooder.join();
  std::printf("read %s: %llu datagrams in 1.5 s, %.2f us of CPU each\n",
              batched ? "in batches of 64 (recvmmsg)   " : "one at a time (poll, recvfrom)",
              static_cast<unsigned long long>(read), 1e6 * cpu / static_cast<double>(read));
}

}  // namespace

int main(int argc, char** argv) {
  double rate = 200000, seconds = 3;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--rate")
      rate = std::atof(argv[i + 1]);
    else if (a == "--seconds")
      seconds = std::atof(argv[i + 1]);
    else {
      std::fprintf(stderr, "usage: link_flood_bench [--rate N] [--seconds S]\n");
      return 2;
    }
  }
  if (!(rate > 0 && seconds > 0)) {
    std::fprintf(stderr, "link_flood_bench: --rate and --seconds must be positive\n");
    return 2;
  }
  read_cost(false);
  read_cost(true);

  BoardServer server(TorsoConfig{}, BoardOptions{});
  std::atomic<bool> stop_board{false};
  std::thread board([&] { server.run(stop_board); });
  LinkOptions o;
  o.board = server.endpoint();
  o.rearm = RearmPolicy::kManual;  // a hold is the flood's doing and stays visible
  LinkPlant plant(o);
  plant.connect();
  plant.rearm();
  Command c;
  for (int k = 0; k < 300; ++k) plant.advance(c), std::this_thread::sleep_for(1ms);
  std::this_thread::sleep_for(5ms);  // nothing in flight when counting starts
  const auto& k = server.counters();
  const auto applied0 = k.commands_applied.load(), received0 = k.received.load();
  const auto sent0 = plant.counters().sent.load(), holds0 = k.holds.load(), stops0 = k.stops.load();
  const double cpu0 = thread_cpu_s(board.native_handle());
  std::atomic<bool> stop_flood{false};
  std::uint64_t flooded = 0;
  std::thread flooder([&] { flood(server.endpoint(), rate, stop_flood, flooded); });
  int samples = 0, not_running = 0;
  const double until = monotonic_s() + seconds;
  for (int i = 0; monotonic_s() < until; ++i) {
    c.target[0] = 0.01 * (i % 2);  // a new target each time: every call sends a command
    plant.advance(c);
    not_running += server.state() != link::BoardState::kRunning;
    ++samples;
    std::this_thread::sleep_for(1ms);
  }
  stop_flood = true;
  flooder.join();
  const auto holds = k.holds.load() - holds0, stops = k.stops.load() - stops0;
  plant.advance(c);
  std::this_thread::sleep_for(20ms);  // the board reads what is left
  const double cpu = thread_cpu_s(board.native_handle()) - cpu0;
  const auto applied = k.commands_applied.load() - applied0, sent = plant.counters().sent.load() - sent0;
  const auto received = k.received.load() - received0;
  std::printf(
      "session under a flood of %.0f a second for %.1f s: %llu of %llu commands applied (%.1f %%), board not "
      "running in %d of %d samples, %llu holds, %llu stops; the board read %llu datagrams with %.2f s of "
      "CPU, "
      "%.2f us each\n",
      static_cast<double>(flooded) / seconds, seconds, static_cast<unsigned long long>(applied),
      static_cast<unsigned long long>(sent), 100.0 * static_cast<double>(applied) / static_cast<double>(sent),
      not_running, samples, static_cast<unsigned long long>(holds), static_cast<unsigned long long>(stops),
      static_cast<unsigned long long>(received), cpu, 1e6 * cpu / static_cast<double>(received));
  stop_board = true;
  board.join();
  return 0;
}
