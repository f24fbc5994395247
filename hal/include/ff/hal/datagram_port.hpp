#pragma once
// A port that moves whole datagrams (the ground link: telemetry out, commands in). Neither call
// blocks: send() either hands the datagram to the link or fails, receive() returns what has
// arrived or nothing.
#include <cstddef>
#include <cstdint>

#include "ff/hal/status.hpp"

namespace ff::hal {

class DatagramPort {
 public:
  // kOk, or kBusError if the link refused it (a full socket buffer, no route): the caller counts it.
  virtual Status send(const std::uint8_t* data, std::size_t size) = 0;
  // The next datagram into `out` (at most `capacity` bytes; a longer one is cut and `size` says
  // its full length), false if none is waiting. A reply to the datagram goes to its sender.
  virtual bool receive(std::uint8_t* out, std::size_t capacity, std::size_t& size) = 0;
  // Sends to the sender of the last datagram received (an acknowledgement).
  virtual Status reply(const std::uint8_t* data, std::size_t size) = 0;

 protected:
  // Never deleted through this interface (a port is owned as its own type): no virtual
  // destructor, so no deleting destructor and no reference to operator delete.
  ~DatagramPort() = default;
};

}  // namespace ff::hal
