#include "plant/link/udp_socket.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace robian {
namespace {

sockaddr_in to_sockaddr(const Endpoint& e) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(e.address);
  a.sin_port = htons(e.port);
  return a;
}

}  // namespace

Endpoint Endpoint::parse(const std::string& text, int min_port) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos) throw std::invalid_argument(text + ": expected ADDRESS:PORT");
  in_addr addr{};
  if (inet_pton(AF_INET, text.substr(0, colon).c_str(), &addr) != 1)
    throw std::invalid_argument(text + ": \"" + text.substr(0, colon) + "\" is not a dotted IPv4 address");
  const std::string port = text.substr(colon + 1);
  char* end = nullptr;
  const long p = std::strtol(port.c_str(), &end, 10);
  if (port.empty() || *end != '\0' || p < min_port || p > 65535)
    throw std::invalid_argument(text + ": port \"" + port + "\" is not in " + std::to_string(min_port) +
                                "-65535");
  return Endpoint{ntohl(addr.s_addr), static_cast<std::uint16_t>(p)};
}

std::string Endpoint::to_string() const {
  char buf[INET_ADDRSTRLEN];
  in_addr a{htonl(address)};
  inet_ntop(AF_INET, &a, buf, sizeof buf);
  return std::string(buf) + ":" + std::to_string(port);
}

UdpSocket::UdpSocket(const Endpoint& local) {
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw std::runtime_error(std::string("cannot open a UDP socket: ") + std::strerror(errno));
  const sockaddr_in a = to_sockaddr(local);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    const int err = errno;
    ::close(fd_);
    throw std::runtime_error(local.to_string() + ": cannot bind: " + std::strerror(err));
  }
  sockaddr_in bound{};
  socklen_t len = sizeof bound;
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&bound), &len);
  local_ = Endpoint{ntohl(bound.sin_addr.s_addr), ntohs(bound.sin_port)};
}

UdpSocket::~UdpSocket() {
  if (fd_ >= 0) ::close(fd_);
}

bool UdpSocket::send_to(const Endpoint& to, std::span<const std::uint8_t> datagram) {
  const sockaddr_in a = to_sockaddr(to);
  const ssize_t n = ::sendto(fd_, datagram.data(), datagram.size(), MSG_DONTWAIT,
                             reinterpret_cast<const sockaddr*>(&a), sizeof a);
  return n == static_cast<ssize_t>(datagram.size());
}

int UdpSocket::set_receive_buffer(int bytes) {
  if (::setsockopt(fd_, SOL_SOCKET, SO_RCVBUFFORCE, &bytes, sizeof bytes) != 0)
    (void)::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &bytes, sizeof bytes);  // within rmem_max
  int granted = 0;
  socklen_t length = sizeof granted;
  (void)::getsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &granted, &length);
  return granted;
}

ReceiveBatch::ReceiveBatch(std::size_t capacity, std::size_t max_size)
    : capacity_(capacity == 0 ? 1 : capacity),
      slot_(max_size + 1),
      bytes_(capacity_ * slot_),
      from_(capacity_),
      iov_(capacity_),
      headers_(capacity_) {
  for (std::size_t i = 0; i < capacity_; ++i) iov_[i] = iovec{bytes_.data() + i * slot_, slot_};
}

std::span<const std::uint8_t> ReceiveBatch::datagram(std::size_t i) const {
  // msg_len is what fitted in the slot: a datagram larger than max_size fills it, max_size + 1.
  return {bytes_.data() + i * slot_, std::min<std::size_t>(headers_[i].msg_len, slot_)};
}

Endpoint ReceiveBatch::from(std::size_t i) const {
  return Endpoint{ntohl(from_[i].sin_addr.s_addr), ntohs(from_[i].sin_port)};
}

std::size_t UdpSocket::receive(ReceiveBatch& batch, int timeout_ms) {
  batch.count_ = 0;
  if (timeout_ms > 0) {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) <= 0 || !(p.revents & POLLIN)) return 0;
  }
  for (std::size_t i = 0; i < batch.capacity_; ++i) {
    msghdr& h = batch.headers_[i].msg_hdr;
    h = msghdr{};
    h.msg_name = &batch.from_[i];
    h.msg_namelen = sizeof(sockaddr_in);
    h.msg_iov = &batch.iov_[i];
    h.msg_iovlen = 1;
    batch.headers_[i].msg_len = 0;
  }
  const int n =
      ::recvmmsg(fd_, batch.headers_.data(), static_cast<unsigned>(batch.capacity_), MSG_DONTWAIT, nullptr);
  batch.count_ = n > 0 ? static_cast<std::size_t>(n) : 0;
  return batch.count_;
}

}  // namespace robian
