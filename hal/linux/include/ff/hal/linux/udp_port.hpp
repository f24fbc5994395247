#pragma once
// The datagram port over UDP/IPv4 (Linux): one non-blocking socket, bound to a local address for
// what comes in, sending to one peer address. Host code.
#include <cstdint>
#include <string>

#include "ff/hal/datagram_port.hpp"

namespace ff::hal::udp {

// "HOST:PORT" with a dotted IPv4 host ("127.0.0.1:5700"); false with `error` naming what is wrong.
bool parse_address(const std::string& text, std::uint32_t& host_be, std::uint16_t& port_be, std::string& error);

class UdpPort final : public DatagramPort {
 public:
  UdpPort() = default;
  ~UdpPort();
  UdpPort(const UdpPort&) = delete;
  UdpPort& operator=(const UdpPort&) = delete;

  // Binds to `local` ("HOST:PORT"; port 0: any) and sends to `peer` ("" : only replies). False
  // with error() on failure. `device`: an interface to bind to (SO_BINDTODEVICE), or "".
  bool open(const std::string& local, const std::string& peer, const std::string& device = "");
  void close();

  Status send(const std::uint8_t* data, std::size_t size) override;
  bool receive(std::uint8_t* out, std::size_t capacity, std::size_t& size) override;
  Status reply(const std::uint8_t* data, std::size_t size) override;

  [[nodiscard]] int fd() const { return fd_; }
  [[nodiscard]] std::uint16_t local_port() const { return local_port_; }  // host order, after open
  [[nodiscard]] const std::string& error() const { return error_; }

 private:
  int fd_ = -1;
  std::uint32_t peer_host_ = 0;  // network order; 0: no peer
  std::uint16_t peer_port_ = 0;
  std::uint32_t from_host_ = 0;  // the last sender
  std::uint16_t from_port_ = 0;
  std::uint16_t local_port_ = 0;
  std::string error_;
};

}  // namespace ff::hal::udp
