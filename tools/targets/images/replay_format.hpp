#pragma once
// The replay input file: a host run's CAN traffic cut into the firmware's own cycles, with the
// run's configuration, for tools/targets (the bare-metal image reads it through semihosting; the
// host tool ff-replay-input writes it and replays it once on the host).
//
// All integers little-endian, doubles as their IEEE-754 bits in a little-endian u64:
//   magic "FFREPLAY", u32 version (2)
//   the run's stored configuration, whole (firmware/app/include/ff/firmware/app/stored_config.hpp: magic "FFCONFIG", its
//     version, joints N, mode, the master's, the executive's and the fault protection's
//     configuration, the model, "CEND"): what the recorded host run was built with
//   u32 startup_records, u32 cycle_records
//   records, each: u8 kind ('S' start-up poll, 'C' cycle), u64 t_ns,
//     u16 n_in,  n_in  frames (received by the firmware: drives' and nav node's frames),
//     u16 n_out, n_out frames (sent by the firmware in the recorded run: NMT, SDO requests, SYNC, RPDOs),
//     'C' only: u8 stepped (the executive ran this cycle), then if stepped N × f64: the command the
//     host firmware computed (rad/s or N·m; for the tolerance report)
//   frame: u32 id, u8 len (0..8), len bytes
//   magic "END!"
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "ff/firmware/app/byte_reader.hpp"

namespace ff::replay {

inline constexpr char kMagic[8] = {'F', 'F', 'R', 'E', 'P', 'L', 'A', 'Y'};
inline constexpr char kEndMagic[4] = {'E', 'N', 'D', '!'};
inline constexpr std::uint32_t kVersion = 2;
inline constexpr std::uint8_t kStartupRecord = 'S';
inline constexpr std::uint8_t kCycleRecord = 'C';
inline constexpr int kMaxFramesPerRecord = 32;

// The byte reader is the firmware's own (firmware/app/include/ff/firmware/app/byte_reader.hpp).
using app::bits_of;
using app::ByteSource;
using app::Reader;

}  // namespace ff::replay
