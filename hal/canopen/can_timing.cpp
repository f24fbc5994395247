// Bus time of CAN frames (see can_timing.hpp for the interface).
//
// Classic CAN (ISO 11898-1, CAN 2.0A/B)
//   standard: SOF, ID[10:0], RTR, IDE=0, r0=0, DLC[3:0], data, CRC-15
//   extended: SOF, ID[28:18], SRR=1, IDE=1, ID[17:0], RTR, r1=0, r0=0, DLC[3:0], data, CRC-15
//   CRC-15 (x^15+x^14+x^10+x^8+x^7+x^4+x^3+1, 0x4599, initial value 0) runs over the unstuffed bits
//   SOF..data. Bit stuffing covers SOF..CRC: after 5 equal consecutive bits a complementary bit is
//   inserted, and that stuff bit starts the next run (a stuff bit after the last CRC bit counts).
//   Fixed tail: CRC delimiter 1, ACK slot 1, ACK delimiter 1, EOF 7, inter-frame space 3 = 13 bits.
//   Remote frames carry the requested length in the DLC and no data field. A classic frame longer
//   than 8 bytes is treated as 8 bytes (DLC 9..15 carry 8 bytes in classic CAN).
//   Worst case: 34 + 8s unstuffed bits (standard), at most floor((34 + 8s - 1)/4) stuff bits, plus
//   13: 55 + 10s; extended 54 + 8s: 80 + 10s.
//
// CAN FD (ISO 11898-1:2015, "ISO CRC")
//   FBFF: SOF, ID[10:0], RRS=0, IDE=0, FDF=1, res=0 | BRS, ESI, DLC[3:0], data
//   FEFF: SOF, ID[28:18], SRR=1, IDE=1, ID[17:0], RRS=0, FDF=1, res=0 | BRS, ESI, DLC, data
//   then the CRC field: stuff count (3-bit Gray code + parity = 4 bits) and CRC-17 (data ≤ 16 bytes)
//   or CRC-21 (> 16 bytes), with fixed stuff bits: one before the stuff count and one after every 4
//   bits of the field (6 for CRC-17, 7 for CRC-21); then CRC delimiter 1, ACK 1, ACK delimiter 1,
//   EOF 7, IFS 3. Dynamic stuffing covers SOF..the last data bit only. A dynamic stuff condition on
//   the very last data bit is met by the first fixed stuff bit (complementary by definition), so it
//   adds no bit. FD has no remote frames: the remote flag is ignored (RRS is always dominant).
//   Lengths above 8 bytes use DLC codes 9..15 = 12, 16, 20, 24, 32, 48, 64 bytes; other lengths are
//   padded up to the next code with zero bytes (as SocketCAN drivers do).
//   Rates: everything before BRS and everything after the CRC delimiter (ACK slot..IFS) at the
//   nominal rate; with BRS set, the bits from BRS through the CRC delimiter (including their stuff
//   bits) at the data rate. (In a real controller the switch happens at the sample points of BRS and
//   of the CRC delimiter, so this model is off by less than one nominal bit per frame.)
//   The exact model needs no CRC value: the CRC field has fixed stuffing, so its length does not
//   depend on its content; only the dynamic part is stuffed bit by bit.
//   Worst case: dynamic stuff bits floor((n - 1)/4) over the n bits SOF..data, of which at most
//   floor((a - 1)/4) fall in the a arbitration-phase bits (SOF..res) — the rest counts at the data
//   rate, which is the longest split.
//
// Durations: each phase's bits * 1e9 / rate, rounded up to the next nanosecond (exact at the usual
// rates: 1 Mbit/s = 1000 ns, 500 kbit/s, 2/5/8 Mbit/s). A zero nominal rate gives 0.
//
// Compiled under the firmware rules: no exceptions, no heap, no recursion.
#include "ff/hal/canopen/can_timing.hpp"

namespace ff::hal::canopen {
namespace {

constexpr std::uint32_t kClassicTailBits = 13;  // CRC delim, ACK slot, ACK delim, EOF 7, IFS 3
constexpr std::uint32_t kFdTailNominalBits = 12;  // ACK slot, ACK delim, EOF 7, IFS 3

// The bit writer: counts bits and stuff bits of a stuffed stream, and the CRC-15 of classic frames.
struct StuffedStream {
  std::uint32_t bits = 0;   // unstuffed bits written
  std::uint32_t stuff = 0;  // stuff bits inserted
  int last = -1;            // level of the previous bit on the wire (stuff bits included)
  int run = 0;              // equal bits in a row on the wire
  std::uint16_t crc = 0;    // CRC-15 register
  bool last_was_stuffed = false;  // the last put() inserted a stuff bit after its bit

  void put(bool bit, bool into_crc) {
    const int b = bit ? 1 : 0;
    if (into_crc) {
      const bool crc_next = bit != (((crc >> 14) & 1u) != 0);
      crc = static_cast<std::uint16_t>((crc << 1) & 0x7FFFu);
      if (crc_next) crc = static_cast<std::uint16_t>(crc ^ 0x4599u);
    }
    ++bits;
    if (b == last) {
      ++run;
    } else {
      last = b;
      run = 1;
    }
    last_was_stuffed = false;
    if (run == 5) {  // insert the complement; it starts a new run of 1
      ++stuff;
      last = 1 - b;
      run = 1;
      last_was_stuffed = true;
    }
  }
  void put_bits(std::uint32_t value, int count, bool into_crc) {
    for (int i = count - 1; i >= 0; --i) put(((value >> i) & 1u) != 0, into_crc);
  }
};

bool is_extended(const CanFrame& f) { return (f.id & CanFrame::kExtendedFlag) != 0; }
bool is_remote(const CanFrame& f) { return (f.id & CanFrame::kRemoteFlag) != 0; }

// Padded FD length and its DLC code.
struct FdLength {
  std::uint8_t bytes;
  std::uint8_t dlc;
};
FdLength fd_length(std::uint8_t len) {
  if (len <= 8) return {len, len};
  if (len <= 12) return {12, 9};
  if (len <= 16) return {16, 10};
  if (len <= 20) return {20, 11};
  if (len <= 24) return {24, 12};
  if (len <= 32) return {32, 13};
  if (len <= 48) return {48, 14};
  return {64, 15};
}

// Writes the identifier fields up to (not including) RTR/RRS: SOF, base ID, and for extended
// frames SRR, IDE, ID[17:0].
void put_identifier(StuffedStream& s, const CanFrame& f, bool into_crc) {
  s.put(false, into_crc);  // SOF
  if (is_extended(f)) {
    const std::uint32_t id = f.id & CanFrame::kExtendedMask;
    s.put_bits(id >> 18, 11, into_crc);
    s.put(true, into_crc);  // SRR
    s.put(true, into_crc);  // IDE
    s.put_bits(id & 0x3FFFFu, 18, into_crc);
  } else {
    s.put_bits(f.id & CanFrame::kStandardMask, 11, into_crc);
  }
}

std::uint32_t ceil_div(std::uint64_t num, std::uint64_t den) {
  return static_cast<std::uint32_t>((num + den - 1) / den);
}

std::uint64_t bits_to_ns(std::uint64_t bits, std::uint32_t rate) {
  if (rate == 0 || bits == 0) return 0;
  return (bits * 1'000'000'000ull + rate - 1) / rate;
}

// Bits of an FD frame split by rate: the nominal part and the part from BRS to the CRC delimiter.
struct FdBits {
  std::uint32_t nominal;
  std::uint32_t data_phase;
};

FdBits fd_bits(const CanFrame& f, StuffingModel model) {
  const FdLength fl = fd_length(f.len > 64 ? std::uint8_t{64} : f.len);
  const std::uint32_t arbitration = is_extended(f) ? 35u : 16u;  // SOF..res
  const std::uint32_t control = 6u;                               // BRS, ESI, DLC
  const std::uint32_t data = 8u * fl.bytes;
  const std::uint32_t crc_len = fl.bytes <= 16 ? 17u : 21u;
  const std::uint32_t crc_field = 4u + crc_len;                        // stuff count + CRC
  const std::uint32_t fixed_stuff = ceil_div(crc_field, 4u);          // 6 or 7
  const std::uint32_t crc_part = crc_field + fixed_stuff + 1u;         // + CRC delimiter

  std::uint32_t arb_stuff = 0;
  std::uint32_t data_stuff = 0;
  if (model == StuffingModel::kWorstCase) {
    const std::uint32_t total = (arbitration + control + data - 1u) / 4u;
    arb_stuff = (arbitration - 1u) / 4u;
    data_stuff = total - arb_stuff;
  } else {
    StuffedStream s;
    put_identifier(s, f, false);
    s.put(false, false);  // RRS
    if (!is_extended(f)) s.put(false, false);  // IDE (standard; extended wrote it before ID[17:0])
    s.put(true, false);   // FDF
    s.put(false, false);  // res
    arb_stuff = s.stuff;  // a stuff bit after res precedes BRS: nominal rate
    s.put((f.flags & CanFrame::kBrsFlag) != 0, false);
    s.put((f.flags & CanFrame::kEsiFlag) != 0, false);
    s.put_bits(fl.dlc, 4, false);
    for (std::uint32_t i = 0; i < fl.bytes; ++i) {
      const std::uint8_t byte = i < f.len ? f.data[i] : std::uint8_t{0};
      s.put_bits(byte, 8, false);
    }
    std::uint32_t stuff = s.stuff;
    if (s.last_was_stuffed) --stuff;  // met by the first fixed stuff bit
    data_stuff = stuff - arb_stuff;
  }

  FdBits out{};
  out.nominal = arbitration + arb_stuff + kFdTailNominalBits;
  out.data_phase = control + data + data_stuff + crc_part;
  return out;
}

}  // namespace

std::uint32_t classic_exact_bits(const CanFrame& f) {
  const std::uint8_t len = f.len > 8 ? std::uint8_t{8} : f.len;
  const bool remote = is_remote(f);
  StuffedStream s;
  put_identifier(s, f, true);
  s.put(remote, true);  // RTR
  // Two dominant bits follow either way: IDE and r0 (standard), r1 and r0 (extended).
  s.put(false, true);
  s.put(false, true);
  s.put_bits(len, 4, true);  // DLC
  if (!remote) {
    for (std::uint8_t i = 0; i < len; ++i) s.put_bits(f.data[i], 8, true);
  }
  const std::uint16_t crc = s.crc;
  s.put_bits(crc, 15, false);
  return s.bits + s.stuff + kClassicTailBits;
}

namespace {
// All bits of a frame, classic or FD, at whatever rate.
std::uint32_t frame_bits(const CanFrame& f, StuffingModel model) {
  if (f.is_fd()) {
    const FdBits b = fd_bits(f, model);
    return b.nominal + b.data_phase;
  }
  if (model == StuffingModel::kExact) return classic_exact_bits(f);
  const std::uint8_t len = is_remote(f) ? std::uint8_t{0} : (f.len > 8 ? std::uint8_t{8} : f.len);
  return classic_worst_case_bits(len, is_extended(f));
}
}  // namespace

std::uint64_t frame_duration_ns(const CanFrame& f, const BusTiming& timing) {
  if (timing.nominal_bit_rate == 0) return 0;
  if (!f.is_fd()) return bits_to_ns(frame_bits(f, timing.stuffing), timing.nominal_bit_rate);
  const FdBits b = fd_bits(f, timing.stuffing);
  const bool brs = (f.flags & CanFrame::kBrsFlag) != 0;
  const std::uint32_t data_rate = (brs && timing.data_bit_rate != 0) ? timing.data_bit_rate : timing.nominal_bit_rate;
  if (data_rate == timing.nominal_bit_rate) return bits_to_ns(std::uint64_t{b.nominal} + b.data_phase, data_rate);
  return bits_to_ns(b.nominal, timing.nominal_bit_rate) + bits_to_ns(b.data_phase, data_rate);
}

}  // namespace ff::hal::canopen
