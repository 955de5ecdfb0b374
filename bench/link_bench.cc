// Loopback round trip of the board link (target: p99 at most 200 us): a command encoded, sent,
// received and decoded by an echo thread that answers with a measurement, itself received and
// decoded, 20,000 times, with and without the HMAC tag. Prints p50, p99 and max.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <thread>
#include <vector>

#include "plant/link/link_protocol.h"
#include "plant/link/udp_socket.h"

using namespace robian;

int main() {
  for (bool keyed : {false, true}) {
    link::Key key;
    key.bytes.fill(0x33);
    const link::Key* k = keyed ? &key : nullptr;
    UdpSocket client(Endpoint{0x7F000001, 0}), board(Endpoint{0x7F000001, 0});
    std::atomic<bool> stop{false};
    std::thread echo([&] {
      ReceiveBatch in(1, link::kMaxDatagram);
      std::uint8_t out[link::kMaxDatagram];
      std::uint64_t counter = 0;
      while (!stop) {
        link::Message m;
        if (board.receive(in, 20) == 0 || link::decode(in.datagram(0), k, m) != link::DecodeError::kOk)
          continue;
        const Endpoint from = in.from(0);
        link::Measurement meas;
        meas.seq = ++counter;
        meas.last_applied_command = std::get<link::Command>(m.payload).seq;
        const std::size_t len = link::encode({counter, meas}, k, out);
        board.send_to(from, {out, len});
      }
    });
    std::vector<double> rtt;
    std::uint8_t out[link::kMaxDatagram];
    ReceiveBatch in(1, link::kMaxDatagram);
    for (std::uint64_t i = 1; i <= 21000; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      link::Command c;
      c.seq = i;
      c.time_s = 1.0;
      const std::size_t len = link::encode({i, c}, k, out);
      client.send_to(board.local(), {out, len});
      link::Message m;
      if (client.receive(in, 100) == 0 || link::decode(in.datagram(0), k, m) != link::DecodeError::kOk)
        continue;
      if (i > 1000)
        rtt.push_back(
            std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
    }
    stop = true;
    echo.join();
    std::sort(rtt.begin(), rtt.end());
    std::printf(
        "loopback round trip%s: p50 %.1f us, p99 %.1f us, max %.1f us over %zu (target p99 <= 200 us)\n",
        keyed ? " with HMAC" : "", rtt[rtt.size() / 2], rtt[rtt.size() * 99 / 100], rtt.back(), rtt.size());
  }
}
