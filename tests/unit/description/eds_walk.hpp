#pragma once
// What the EDS walks (eds_emulator_test.cpp over the emulators, eds_controller_node_test.cpp over
// the controller's node) share: an upload's outcome from the reply frame, a value cut to an
// object's size, and an object's name for the failure messages.
#include <cstdint>
#include <cstdio>
#include <string>

#include "ff/hal/canopen/protocol.hpp"
#include "ff/tools/description/eds.hpp"

namespace ff::test::eds_walk {

struct Upload {
  std::uint32_t code = 0xFFFFFFFFu;  // 0 or the abort code (0xFFFFFFFF: no answer)
  std::uint32_t value = 0;
  std::uint8_t size = 0;
};

// The outcome of an upload of (index, sub) from the server's reply (len 0: none).
inline Upload upload_outcome(const hal::CanFrame& reply, std::uint16_t index, std::uint8_t sub) {
  namespace co = hal::canopen;
  Upload u;
  if (reply.len == 0) return u;
  const co::SdoMessage m = co::decode_sdo(reply);
  if (m.kind == co::SdoKind::kAbort) {
    u.code = m.value;
  } else if (m.kind == co::SdoKind::kUploadReply && m.index == index && m.sub == sub) {
    u.code = 0;
    u.value = m.value;
    u.size = m.size;
  }
  return u;
}

inline std::uint32_t masked(std::int64_t v, std::uint8_t size) {
  const auto u = static_cast<std::uint32_t>(v);
  return size >= 4 ? u : u & ((1u << (8u * size)) - 1u);
}

inline std::string name(std::uint16_t index, std::uint8_t sub) {
  char b[16];
  std::snprintf(b, sizeof(b), "0x%04X:%02X", index, sub);
  return b;
}
inline std::string name(const description::EdsObject& o) { return name(o.index, o.sub); }

}  // namespace ff::test::eds_walk
