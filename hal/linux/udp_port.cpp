#include "ff/hal/linux/udp_port.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace ff::hal::udp {
namespace {

sockaddr_in to_sockaddr(std::uint32_t host_be, std::uint16_t port_be) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = host_be;
  a.sin_port = port_be;
  return a;
}

// The socket calls take the generic sockaddr; sockaddr_in is its IPv4 form.
const sockaddr* generic(const sockaddr_in* a) {
  return reinterpret_cast<const sockaddr*>(a);  // NOLINT(cppcoreguidelines-pro-type-reinterpret-cast): see above
}
sockaddr* generic(sockaddr_in* a) {
  return reinterpret_cast<sockaddr*>(a);  // NOLINT(cppcoreguidelines-pro-type-reinterpret-cast): see above
}

}  // namespace

bool parse_address(const std::string& text, std::uint32_t& host_be, std::uint16_t& port_be, std::string& error) {
  const std::size_t colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == text.size()) {
    error = "'" + text + "' is not HOST:PORT (e.g. 127.0.0.1:5700)";
    return false;
  }
  in_addr a{};
  if (inet_pton(AF_INET, text.substr(0, colon).c_str(), &a) != 1) {
    error = "'" + text + "': '" + text.substr(0, colon) + "' is not a dotted IPv4 address";
    return false;
  }
  const std::string port = text.substr(colon + 1);
  long p = -1;
  if (port.find_first_not_of("0123456789") == std::string::npos && port.size() <= 5) p = std::stol(port);
  if (p < 0 || p > 65535) {
    error = "'" + text + "': port '" + port + "' is not in 0..65535";
    return false;
  }
  host_be = a.s_addr;
  port_be = htons(static_cast<std::uint16_t>(p));
  return true;
}

UdpPort::~UdpPort() { close(); }

bool UdpPort::open(const std::string& local, const std::string& peer, const std::string& device) {
  close();
  std::uint32_t lh = 0;
  std::uint16_t lp = 0;
  if (!parse_address(local, lh, lp, error_)) return false;
  if (!peer.empty() && !parse_address(peer, peer_host_, peer_port_, error_)) return false;
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) {
    error_ = std::string("socket(AF_INET, SOCK_DGRAM): ") + std::strerror(errno);
    return false;
  }
  if (!device.empty() &&
      ::setsockopt(fd_, SOL_SOCKET, SO_BINDTODEVICE, device.c_str(), static_cast<socklen_t>(device.size())) != 0) {
    error_ = "SO_BINDTODEVICE " + device + ": " + std::strerror(errno);
    close();
    return false;
  }
  const sockaddr_in a = to_sockaddr(lh, lp);
  if (::bind(fd_, generic(&a), sizeof a) != 0) {
    error_ = "bind " + local + ": " + std::strerror(errno);
    close();
    return false;
  }
  sockaddr_in bound{};
  socklen_t len = sizeof bound;
  if (::getsockname(fd_, generic(&bound), &len) == 0) local_port_ = ntohs(bound.sin_port);
  return true;
}

void UdpPort::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

Status UdpPort::send(const std::uint8_t* data, std::size_t size) {
  if (fd_ < 0 || peer_port_ == 0) return Status::kNotReady;
  const sockaddr_in a = to_sockaddr(peer_host_, peer_port_);
  const ssize_t n = ::sendto(fd_, data, size, 0, generic(&a), sizeof a);
  return n == static_cast<ssize_t>(size) ? Status::kOk : Status::kBusError;
}

Status UdpPort::reply(const std::uint8_t* data, std::size_t size) {
  if (fd_ < 0 || from_port_ == 0) return Status::kNotReady;
  const sockaddr_in a = to_sockaddr(from_host_, from_port_);
  const ssize_t n = ::sendto(fd_, data, size, 0, generic(&a), sizeof a);
  return n == static_cast<ssize_t>(size) ? Status::kOk : Status::kBusError;
}

bool UdpPort::receive(std::uint8_t* out, std::size_t capacity, std::size_t& size) {
  if (fd_ < 0) return false;
  sockaddr_in from{};
  socklen_t len = sizeof from;
  // MSG_TRUNC: the return value is the datagram's full length even when it is cut to `capacity`.
  const ssize_t n = ::recvfrom(fd_, out, capacity, MSG_TRUNC, generic(&from), &len);
  if (n < 0) return false;
  size = static_cast<std::size_t>(n);
  from_host_ = from.sin_addr.s_addr;
  from_port_ = from.sin_port;
  return true;
}

}  // namespace ff::hal::udp
