// The CiA 301 / 402 codec of hal/canopen (protocol.hpp): an arbitrary frame through every decoder.
// Properties:
//   - classify() names a service whose COB-ID function gives the identifier back;
//   - a frame a decoder accepts, re-encoded from what it decoded, decodes to the same message, and
//     is byte for byte the frame itself where the encoding is canonical (NMT, SYNC, EMCY, heartbeat
//     up to the node-guarding toggle bit, SDO aborts and upload requests/download replies);
//   - an SDO message encoded from the input's bytes decodes to itself (encode → decode);
//   - the statusword decoder agrees with the canonical statusword of every state, whatever the
//     other bits; the little-endian packers round-trip.
#include <cstring>

#include "ff/hal/canopen/protocol.hpp"
#include "fuzz_common.hpp"

namespace co = ff::hal::canopen;
using ff::hal::CanFrame;
using ff::fuzz::describe_frame;
using ff::fuzz::hex;

namespace {

bool classic_standard(const CanFrame& f) {
  return (f.id & (CanFrame::kExtendedFlag | CanFrame::kRemoteFlag | CanFrame::kErrorFlag)) == 0 && !f.is_fd();
}

// A data frame with an 11-bit identifier, classic or FD (a SYNC is either, on an FD bus).
bool standard_data(const CanFrame& f) {
  return (f.id & (CanFrame::kExtendedFlag | CanFrame::kRemoteFlag | CanFrame::kErrorFlag)) == 0;
}

bool same_bytes(const CanFrame& a, const CanFrame& b) {
  return a.id == b.id && a.len == b.len && a.flags == b.flags && std::memcmp(a.data.data(), b.data.data(), a.len) == 0;
}

bool same_sdo(const co::SdoMessage& a, const co::SdoMessage& b) {
  return a.kind == b.kind && a.index == b.index && a.sub == b.sub && a.size == b.size && a.value == b.value;
}

void check_classify(std::uint32_t id) {
  const co::CobId c = co::classify(id);
  const std::uint32_t std_id = id & CanFrame::kStandardMask;
  switch (c.service) {
    case co::Service::kNmt: FF_PROPERTY(std_id == co::kNmtId, hex(id)); break;
    case co::Service::kSync: FF_PROPERTY(std_id == co::kSyncId, hex(id)); break;
    case co::Service::kEmcy: FF_PROPERTY(co::emcy_id(c.node) == std_id, hex(id)); break;
    case co::Service::kTpdo:
      FF_PROPERTY(c.pdo >= 1 && c.pdo <= 4 && co::tpdo_id(c.pdo, c.node) == std_id, hex(id));
      break;
    case co::Service::kRpdo:
      FF_PROPERTY(c.pdo >= 1 && c.pdo <= 4 && co::rpdo_id(c.pdo, c.node) == std_id, hex(id));
      break;
    case co::Service::kSdoTx: FF_PROPERTY(co::sdo_tx_id(c.node) == std_id, hex(id)); break;
    case co::Service::kSdoRx: FF_PROPERTY(co::sdo_rx_id(c.node) == std_id, hex(id)); break;
    case co::Service::kHeartbeat: FF_PROPERTY(co::heartbeat_id(c.node) == std_id, hex(id)); break;
    case co::Service::kOther: FF_PROPERTY(c.node == 0, hex(id)); break;
  }
  if (c.service != co::Service::kNmt && c.service != co::Service::kSync && c.service != co::Service::kOther)
    FF_PROPERTY(c.node >= 1 && c.node <= 127, hex(id));
}

void check_decoders(const CanFrame& f) {
  check_classify(f.id);
  const auto what = [&f] { return describe_frame(f); };  // only built when a property fails

  co::NmtCommand cs{};
  std::uint8_t node = 0;
  if (co::decode_nmt(f, cs, node)) {
    FF_PROPERTY(classic_standard(f), what());
    FF_PROPERTY(same_bytes(co::encode_nmt(cs, node), f), what());
  }

  std::uint8_t counter = 0;
  if (co::decode_sync(f, counter)) {
    FF_PROPERTY(standard_data(f) && f.len <= 1, what());
    const CanFrame e = co::encode_sync(counter);
    std::uint8_t again = 0xFF;
    FF_PROPERTY(co::decode_sync(e, again) && again == counter, what());
    // A SYNC counter is 1..240 (CiA 301): only then is the frame canonical (as a classic frame: an
    // FD SYNC carries the same bytes).
    CanFrame as_classic = f;
    as_classic.flags = 0;
    if (f.len == 0 || counter != 0) FF_PROPERTY(same_bytes(e, as_classic), what());
  }

  co::NmtState state{};
  if (co::decode_heartbeat(f, node, state)) {
    FF_PROPERTY(classic_standard(f) && f.len == 1, what());
    CanFrame untoggled = f;
    untoggled.data[0] &= 0x7Fu;
    FF_PROPERTY(same_bytes(co::encode_heartbeat(node, state), untoggled), what());
  }

  co::Emergency em;
  if (co::decode_emcy(f, node, em)) {
    FF_PROPERTY(classic_standard(f) && f.len == 8, what());
    FF_PROPERTY(same_bytes(co::encode_emcy(node, em), f), what());
  }

  const co::SdoMessage m = co::decode_sdo(f);
  if (m.kind != co::SdoKind::kUnknown) {
    FF_PROPERTY(classic_standard(f) && f.len == 8, what());
    const co::CobId c = co::classify(f.id);
    const bool to_server = c.service == co::Service::kSdoRx;
    CanFrame e;
    switch (m.kind) {
      case co::SdoKind::kDownloadRequest:
        FF_PROPERTY(to_server && m.size >= 1 && m.size <= 4, what());
        e = co::encode_sdo_download(c.node, m.index, m.sub, m.value, m.size);
        break;
      case co::SdoKind::kUploadRequest:
        FF_PROPERTY(to_server, what());
        e = co::encode_sdo_upload_request(c.node, m.index, m.sub);
        break;
      case co::SdoKind::kDownloadReply:
        FF_PROPERTY(!to_server, what());
        e = co::encode_sdo_download_reply(c.node, m.index, m.sub);
        break;
      case co::SdoKind::kUploadReply:
        FF_PROPERTY(!to_server && m.size >= 1 && m.size <= 4, what());
        e = co::encode_sdo_upload_reply(c.node, m.index, m.sub, m.value, m.size);
        break;
      case co::SdoKind::kAbort:
        e = co::encode_sdo_abort(c.node, m.index, m.sub, m.value, to_server);
        FF_PROPERTY(same_bytes(e, f), what());
        break;
      case co::SdoKind::kUnknown: break;
    }
    if (m.kind == co::SdoKind::kDownloadRequest || m.kind == co::SdoKind::kUploadReply)
      FF_PROPERTY(m.size == 4 || m.value < (1u << (8u * m.size)), what());
    FF_PROPERTY(same_sdo(co::decode_sdo(e), m), what() + " re-encoded as " + describe_frame(e));
    FF_PROPERTY(e.id == f.id && e.len == 8, what());
  }
}

// encode → decode for an SDO message built from the input.
void check_sdo_encoders(ff::fuzz::Bytes& in) {
  const auto node = static_cast<std::uint8_t>(1 + in.u8() % 127);
  const std::uint16_t index = in.u16();
  const std::uint8_t sub = in.u8();
  const std::uint32_t value = in.u32();
  const auto size = static_cast<std::uint8_t>(1 + in.u8() % 4);
  const std::uint32_t masked = size == 4 ? value : value & ((1u << (8u * size)) - 1u);
  const auto what = [&] {
    return "node " + std::to_string(node) + " " + hex(index) + ":" + hex(sub) + " value " + hex(value) + " size " +
           std::to_string(size);
  };

  co::SdoMessage m = co::decode_sdo(co::encode_sdo_download(node, index, sub, value, size));
  FF_PROPERTY(m.kind == co::SdoKind::kDownloadRequest && m.index == index && m.sub == sub && m.size == size &&
                  m.value == masked,
              what());
  m = co::decode_sdo(co::encode_sdo_upload_reply(node, index, sub, value, size));
  FF_PROPERTY(m.kind == co::SdoKind::kUploadReply && m.index == index && m.sub == sub && m.size == size &&
                  m.value == masked,
              what());
  m = co::decode_sdo(co::encode_sdo_upload_request(node, index, sub));
  FF_PROPERTY(m.kind == co::SdoKind::kUploadRequest && m.index == index && m.sub == sub, what());
  m = co::decode_sdo(co::encode_sdo_download_reply(node, index, sub));
  FF_PROPERTY(m.kind == co::SdoKind::kDownloadReply && m.index == index && m.sub == sub, what());
  for (const bool to_server : {true, false}) {
    m = co::decode_sdo(co::encode_sdo_abort(node, index, sub, value, to_server));
    FF_PROPERTY(m.kind == co::SdoKind::kAbort && m.index == index && m.sub == sub && m.value == value, what());
  }

  co::Emergency e;
  e.error_code = index;
  e.error_register = sub;
  for (std::size_t i = 0; i < e.manufacturer.size(); ++i) e.manufacturer[i] = static_cast<std::uint8_t>(value >> (i % 4 * 8));
  co::Emergency back;
  std::uint8_t n = 0;
  FF_PROPERTY(co::decode_emcy(co::encode_emcy(node, e), n, back) && n == node && back.error_code == e.error_code &&
                  back.error_register == e.error_register && back.manufacturer == e.manufacturer,
              what());

  // Statusword: the canonical word of a state, with any bits the decoder must ignore.
  const auto s = static_cast<co::DriveState>(in.u8() % 8);
  const std::uint16_t extra = in.u16();
  const std::uint16_t canonical = co::statusword_for(s);
  // Bits 0-3, 5 and 6 carry the state; bit 5 (quick stop) is "don't care" in the states whose
  // mask is 0x4F. Set only bits outside the state's own mask.
  const bool mask_4f = s == co::DriveState::kNotReadyToSwitchOn || s == co::DriveState::kSwitchOnDisabled ||
                       s == co::DriveState::kFaultReactionActive || s == co::DriveState::kFault;
  const std::uint16_t mask = mask_4f ? 0x4Fu : 0x6Fu;
  const auto sw = static_cast<std::uint16_t>(canonical | (extra & ~mask));
  FF_PROPERTY(co::decode_statusword(sw) == s, std::string(co::to_string(s)) + " statusword " + hex(sw));

  std::uint8_t buf[4];
  co::put_u32(buf, value);
  FF_PROPERTY(co::get_u32(buf) == value && co::get_i32(buf) == static_cast<std::int32_t>(value), what());
  co::put_u16(buf, index);
  FF_PROPERTY(co::get_u16(buf) == index && buf[0] == (index & 0xFFu), what());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ff::fuzz::Bytes in(data, size);
  while (!in.empty()) {
    const std::uint8_t op = in.u8();
    if (op & 0x80u) {
      check_sdo_encoders(in);
    } else {
      check_decoders(ff::fuzz::read_frame(in));
    }
  }
  return 0;
}
