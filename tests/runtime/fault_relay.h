// An in-process UDP relay for fault tests: the client talks to the relay, the relay to the
// board, and in each direction it can lose datagrams (at random and in bursts), delay them with
// jitter (which reorders them), duplicate them and corrupt them. Deterministic for a seed.
#pragma once

#include <atomic>
#include <mutex>
#include <optional>
#include <queue>
#include <random>
#include <thread>
#include <vector>

#include "plant/link/udp_socket.h"

namespace robian::testing {

struct Faults {
  double loss = 0.0;         // probability a datagram is dropped
  double burst_start = 0.0;  // probability a burst of losses starts at a datagram
  int burst_length = 0;      // datagrams dropped in a burst
  double delay_s = 0.0;      // added to every datagram
  double jitter_s = 0.0;     // uniform extra delay in [0, jitter]: reorders
  double duplicate = 0.0;    // probability a datagram is sent twice
  double corrupt = 0.0;      // probability one byte is flipped
  bool blackout = false;     // drop everything (a cable pulled)
};

class FaultRelay {
 public:
  FaultRelay(const Endpoint& board, std::uint64_t seed)
      : board_(board),
        client_side_(Endpoint{0x7F000001, 0}),
        board_side_(Endpoint{0x7F000001, 0}),
        rng_(seed) {
    thread_ = std::thread([this] { run(); });
  }
  ~FaultRelay() {
    stop_ = true;
    thread_.join();
  }
  Endpoint endpoint() const { return client_side_.local(); }
  void set_faults(const Faults& f) {
    std::lock_guard lock(mutex_);
    faults_ = f;
  }
  std::uint64_t dropped() const { return dropped_; }
  std::uint64_t duplicated() const { return duplicated_; }
  std::uint64_t corrupted() const { return corrupted_; }

 private:
  struct Pending {
    double at;
    bool to_board;
    std::vector<std::uint8_t> bytes;
    bool operator>(const Pending& o) const { return at > o.at; }
  };
  static double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
  }
  void take(UdpSocket& from_socket, bool to_board) {
    ReceiveBatch& batch = to_board ? from_client_batch_ : from_board_batch_;
    for (std::size_t count; (count = from_socket.receive(batch, 0)) > 0;)
      for (std::size_t i = 0; i < count; ++i) pass(batch.datagram(i), batch.from(i), to_board);
  }
  void pass(std::span<const std::uint8_t> datagram, const Endpoint& from, bool to_board) {
    if (to_board) client_ = from;
    Faults f;
    {
      std::lock_guard lock(mutex_);
      f = faults_;
    }
    std::uniform_real_distribution<double> u(0.0, 1.0);
    if (burst_left_ == 0 && u(rng_) < f.burst_start) burst_left_ = f.burst_length;
    if (f.blackout || burst_left_ > 0 || u(rng_) < f.loss) {
      if (burst_left_ > 0) --burst_left_;
      ++dropped_;
      return;
    }
    std::vector<std::uint8_t> bytes(datagram.begin(), datagram.end());
    if (u(rng_) < f.corrupt && !bytes.empty()) {
      bytes[rng_() % bytes.size()] ^= static_cast<std::uint8_t>(1 + rng_() % 255);
      ++corrupted_;
    }
    const int copies = u(rng_) < f.duplicate ? 2 : 1;
    duplicated_ += copies - 1;
    for (int c = 0; c < copies; ++c) queue_.push({now() + f.delay_s + f.jitter_s * u(rng_), to_board, bytes});
  }
  void run() {
    while (!stop_) {
      take(client_side_, true);
      take(board_side_, false);
      while (!queue_.empty() && queue_.top().at <= now()) {
        const Pending& p = queue_.top();
        if (p.to_board)
          board_side_.send_to(board_, p.bytes);
        else if (client_)
          client_side_.send_to(*client_, p.bytes);
        queue_.pop();
      }
      std::this_thread::sleep_for(std::chrono::microseconds(100));
    }
  }

  Endpoint board_;
  UdpSocket client_side_, board_side_;
  ReceiveBatch from_client_batch_{64, 2048}, from_board_batch_{64, 2048};
  std::optional<Endpoint> client_;
  std::mt19937_64 rng_;
  std::mutex mutex_;
  Faults faults_;
  int burst_left_ = 0;
  std::priority_queue<Pending, std::vector<Pending>, std::greater<>> queue_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> dropped_{0}, duplicated_{0}, corrupted_{0};
  std::thread thread_;
};

}  // namespace robian::testing
