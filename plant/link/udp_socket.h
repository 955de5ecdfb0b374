// A UDP socket for the board link: bind, send to an endpoint, receive in batches with a timeout.
// IPv4, Linux (recvmmsg). Construction (which binds) throws std::runtime_error naming the address;
// send and receive never throw or block longer than asked.
#pragma once

#include <netinet/in.h>
#include <sys/socket.h>

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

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

// Room for up to `capacity` datagrams of up to `max_size` bytes, filled by one system call, so
// that a flood costs the reader one call per batch instead of a poll and a read per datagram.
// Allocates only when constructed.
class ReceiveBatch {
 public:
  ReceiveBatch(std::size_t capacity, std::size_t max_size);
  ReceiveBatch(const ReceiveBatch&) = delete;
  ReceiveBatch& operator=(const ReceiveBatch&) = delete;

  std::size_t size() const { return count_; }  // datagrams in the last receive
  // The i-th datagram's bytes: empty for an empty datagram, max_size + 1 bytes for one larger
  // than max_size (truncated, so that a decoder refuses it as too long).
  std::span<const std::uint8_t> datagram(std::size_t i) const;
  Endpoint from(std::size_t i) const;

 private:
  friend class UdpSocket;
  std::size_t capacity_, slot_;
  std::size_t count_ = 0;
  std::vector<std::uint8_t> bytes_;
  std::vector<sockaddr_in> from_;
  std::vector<iovec> iov_;
  std::vector<mmsghdr> headers_;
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
  // Waits up to timeout_ms (0: only what is there) for datagrams, and reads as many as are
  // waiting, up to the batch's capacity; returns how many (0: none came). An empty datagram is
  // one datagram, of size 0.
  std::size_t receive(ReceiveBatch& batch, int timeout_ms);

 private:
  int fd_ = -1;
  Endpoint local_;
};

}  // namespace robian
