// A UDP socket for the board link: bind, send to an endpoint, receive with a timeout. IPv4.
// Construction (which binds) throws std::runtime_error naming the address; send and receive never
// throw or block longer than asked.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

namespace robian {

struct Endpoint {
  std::uint32_t address = 0x7F000001;  // host byte order; 127.0.0.1
  std::uint16_t port = 0;
  // "127.0.0.1:9000" (or "host:port" of a dotted IPv4); throws std::invalid_argument naming it.
  // A peer's port is 1 to 65535; an address to bind may take min_port 0, any free port.
  static Endpoint parse(const std::string& text, int min_port = 1);
  std::string to_string() const;
  friend bool operator==(const Endpoint&, const Endpoint&) = default;
};

class UdpSocket {
 public:
  // Binds to `local` (port 0: any free port).
  explicit UdpSocket(const Endpoint& local);
  ~UdpSocket();
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;

  Endpoint local() const { return local_; }
  // Asks the system for a receive buffer of `bytes` (beyond net.core.rmem_max where the process
  // may); returns the size granted. Datagrams that arrive while the owner is not scheduled wait
  // there instead of being dropped.
  int set_receive_buffer(int bytes);
  // False if the datagram could not be handed to the system (its buffer full, no route...).
  bool send_to(const Endpoint& to, std::span<const std::uint8_t> datagram);
  // Waits up to timeout_ms (0: only what is there) for one datagram; returns its size (0 if none),
  // its sender in `from`. Datagrams larger than `buffer` are truncated and reported as such by a
  // size of buffer.size() + 1.
  std::size_t receive(std::span<std::uint8_t> buffer, Endpoint& from, int timeout_ms);

 private:
  int fd_ = -1;
  Endpoint local_;
};

}  // namespace robian
