#include "ff/tools/run/stored_config_writer.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "ff/firmware/app/byte_reader.hpp"
#include "ff/firmware/joint_counts.hpp"
#include "ff/tools/description/converters.hpp"
#include "ff/tools/run/setup.hpp"

namespace ff::tools {

namespace {

// Little-endian, byte by byte: the same bytes on any host.
class ByteWriter {
 public:
  explicit ByteWriter(std::vector<std::uint8_t>& out) : out_(out) {}
  void u8(std::uint8_t v) { out_.push_back(v); }
  void u16(std::uint16_t v) {
    u8(static_cast<std::uint8_t>(v & 0xFFu));
    u8(static_cast<std::uint8_t>(v >> 8));
  }
  void u32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) u8(static_cast<std::uint8_t>((v >> (8 * i)) & 0xFFu));
  }
  void u64(std::uint64_t v) {
    u32(static_cast<std::uint32_t>(v & 0xFFFFFFFFu));
    u32(static_cast<std::uint32_t>(v >> 32));
  }
  void i32(std::int32_t v) { u32(static_cast<std::uint32_t>(v)); }
  void f64(double d) { u64(app::bits_of(d)); }
  void raw(const char* p, std::size_t n) { out_.insert(out_.end(), p, p + n); }
  void m3(const Eigen::Matrix3d& m) {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) f64(m(r, c));
  }
  void v3(const Eigen::Vector3d& v) {
    for (int i = 0; i < 3; ++i) f64(v(i));
  }
  void body(const model::BodyInertia& b) {
    f64(b.mass);
    v3(b.com);
    m3(b.inertia_com);
  }

 private:
  std::vector<std::uint8_t>& out_;
};

template <int N>
bool write_n(const description::Scenario& s, description::Mode mode, description::VelocityDrive drive,
             std::vector<std::uint8_t>& out, std::string& error) {
  model::ModelParams<N> params;
  if (!description::to_model_params<N>(s.robot, params, error)) return false;
  encode_stored_config<N>(controller_config<N>(s, mode, drive), params, out);
  // Read back with the firmware's reader: refuses what a target would refuse.
  app::ControllerConfig<N> config;
  model::ModelParams<N> back;
  return decode_stored_config<N>(out, s.source_file, config, back, error);
}

}  // namespace

// The bus assignment: u8 bus_count, per joint {u8 node-id, u8 bus}, u8 nav node-id, nav bus, fd_buses.
template <int N>
void encode_buses(const canopen::BusAssignment& b, ByteWriter& w) {
  w.u8(b.bus_count);
  for (std::size_t j = 0; j < static_cast<std::size_t>(N); ++j) {
    w.u8(b.joint_node[j]);
    w.u8(b.joint_bus[j]);
  }
  w.u8(b.nav_node);
  w.u8(b.nav_bus);
  w.u8(b.fd_buses);
}

template <int N>
void encode_master(const canopen::MasterConfig& m, ByteWriter& w) {
  w.u32(m.rated_torque_mnm);
  w.u8(m.navigation_node ? 1 : 0);
  w.u32(m.boot_timeout_ms);
  w.u32(m.sdo_timeout_ms);
  w.u32(m.enable_timeout_ms);
  w.u32(m.heartbeat_consumer_ms);
  w.f64(m.cycle_period_s);
  w.u16(m.heartbeat_period_ms);
  encode_buses<N>(m.buses, w);
}

namespace {

template <int N>
void encode_executive(const executive::ExecutiveConfig& e, ByteWriter& w) {
  w.f64(e.inner_period);
  w.i32(e.minor_frames_per_outer);
  w.f64(e.gains.kp);
  w.f64(e.gains.ko);
  w.m3(e.gains.k_lv);
  w.m3(e.gains.k_av);
  w.f64(e.gains.alpha_l);
  w.f64(e.gains.alpha_a);
  w.f64(e.gains.beta_l);
  w.f64(e.gains.beta_a);
  w.v3(e.path.displacement);
  w.f64(e.path.duration);
  w.v3(e.path.rotation_axis);
  w.f64(e.path.rotation_angle);
  const control::NullSpaceGains& ns = e.gains.null_space;
  w.u8(e.gains.task_rows);
  w.u8(static_cast<std::uint8_t>(ns.form));
  for (std::size_t i = 0; i < static_cast<std::size_t>(N); ++i) w.f64(ns.damping[i]);
  w.f64(ns.singular_eigenvalue);
  w.u8(ns.reaction ? 1 : 0);
  w.f64(ns.attitude_gain);
  w.f64(ns.reaction_damping);
}

void encode_commands(const app::CommandLimits& cl, ByteWriter& w) {
  w.f64(cl.max_duration_s);
  w.f64(cl.quaternion_tolerance);
  w.f64(cl.reach_margin);
  w.f64(cl.dls_damping);
  w.i32(cl.per_cycle);
}

void encode_node(const app::BusNodeConfig& node, ByteWriter& w) {
  w.u8(node.node_id);
  w.u8(node.bus);
  w.u16(node.heartbeat_ms);
  w.u8(node.telemetry_every);
  w.u32(node.serial);
}

}  // namespace

template <int N>
void encode_stored_config(const app::ControllerConfig<N>& config, const model::ModelParams<N>& p,
                          std::vector<std::uint8_t>& out) {
  ByteWriter w(out);
  w.raw(app::kConfigMagic, sizeof app::kConfigMagic);
  w.u32(app::kConfigVersion);
  w.u32(static_cast<std::uint32_t>(N));
  w.u8(config.executive.mode == executive::InputMode::kVelocity ? 1 : 0);
  encode_master<N>(config.master, w);
  encode_executive<N>(config.executive, w);
  w.u32(config.warmup_cycle_limit);
  encode_commands(config.commands, w);
  encode_node(config.node, w);
  const fault::FaultConfig<N>& f = config.faults;
  for (int i = 0; i < N; ++i) w.f64(f.position_min(i));
  for (int i = 0; i < N; ++i) w.f64(f.position_max(i));
  for (int i = 0; i < N; ++i) w.f64(f.velocity_max(i));
  for (int i = 0; i < N; ++i) w.f64(f.torque_max(i));
  for (int i = 0; i < N; ++i) w.f64(f.command_max(i));
  w.u64(f.joint_stale_ns);
  w.u64(f.nav_stale_ns);
  w.f64(f.encoder_tolerance_rad);
  w.f64(f.implausible_joint_rate);
  w.f64(f.nav_position_limit_m);
  w.f64(f.implausible_base_speed);
  w.f64(f.implausible_base_rate);
  w.i32(f.slip_run_limit);
  w.f64(f.rest_velocity_rad_s);
  w.f64(f.hold_damping);
  w.i32(f.safety.rest_frames);
  w.u64(f.safety.safe_hold_timeout_ns);
  w.body(p.base);
  for (std::size_t i = 0; i < static_cast<std::size_t>(N); ++i) {
    w.m3(p.joint_placement[i].rotation);
    w.v3(p.joint_placement[i].translation);
    w.v3(p.joint_axis[i]);
    w.body(p.link[i]);
  }
  w.m3(p.end_effector.rotation);
  w.v3(p.end_effector.translation);
  w.raw(app::kConfigEndMagic, sizeof app::kConfigEndMagic);
}

bool write_stored_config(const description::Scenario& s, description::Mode mode, description::VelocityDrive drive,
                         std::vector<std::uint8_t>& out, std::string& error) {
  out.clear();
  const std::size_t n = s.robot.joints.size();
#define FF_DISPATCH(N) \
  if (n == N) return write_n<N>(s, mode, drive, out, error);
  FF_FOR_EACH_JOINT_COUNT(FF_DISPATCH)
#undef FF_DISPATCH
  const std::string who = s.robot.source_file.empty() ? s.source_file : s.robot.source_file;
  error = who + ": robot '" + s.robot.name + "' has " + std::to_string(n) +
          " joints: the firmware is not built for that joint count (FF_JOINT_COUNTS)";
  return false;
}

bool load_stored_config_file(const std::string& path, std::vector<std::uint8_t>& bytes, app::StoredConfigHeader& h,
                             std::string& error) {
  bytes.clear();
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) {
    error = path + ": cannot be opened: " + std::strerror(errno);
    return false;
  }
  std::uint8_t block[4096];
  for (;;) {
    const std::size_t k = std::fread(block, 1, sizeof block, f);
    bytes.insert(bytes.end(), block, block + k);
    if (k < sizeof block) break;
  }
  const bool read_error = std::ferror(f) != 0;
  std::fclose(f);
  if (read_error) {
    error = path + ": read error";
    return false;
  }
  app::MemorySource src(bytes.data(), bytes.size());
  app::Reader in(src);
  if (!app::read_config_header(in, h)) {
    if (bytes.size() >= sizeof app::kConfigMagic && std::memcmp(bytes.data(), app::kConfigMagic, sizeof app::kConfigMagic) == 0)
      error = path + ": a stored configuration of version " + std::to_string(h.version) +
              ", this firmware reads version " + std::to_string(app::kConfigVersion) + " (or its header is truncated)";
    else
      error = path + ": not a stored configuration (no FFCONFIG header; write one with `freefloat config`)";
    return false;
  }
  return true;
}

template <int N>
bool decode_stored_config(const std::vector<std::uint8_t>& bytes, const std::string& who, app::ControllerConfig<N>& config,
                          model::ModelParams<N>& params, std::string& error) {
  app::MemorySource src(bytes.data(), bytes.size());
  app::Reader in(src);
  app::StoredConfigHeader h;
  if (!app::read_config_header(in, h)) {
    error = who + ": not a stored configuration of version " + std::to_string(app::kConfigVersion);
    return false;
  }
  const char* what = nullptr;
  if (!app::read_config<N>(in, h, config, params, what)) {
    error = who + ": " + (what != nullptr ? what : "stored configuration refused");
    return false;
  }
  if (src.position() != bytes.size()) {
    error = who + ": " + std::to_string(bytes.size() - src.position()) + " bytes after the end of the stored configuration";
    return false;
  }
  return true;
}

#define FF_INSTANTIATE(N)                                                                                            \
  template void encode_stored_config<N>(const app::ControllerConfig<N>&, const model::ModelParams<N>&,               \
                                        std::vector<std::uint8_t>&);                                                 \
  template bool decode_stored_config<N>(const std::vector<std::uint8_t>&, const std::string&, app::ControllerConfig<N>&, \
                                        model::ModelParams<N>&, std::string&);
FF_FOR_EACH_JOINT_COUNT(FF_INSTANTIATE)
#undef FF_INSTANTIATE

}  // namespace ff::tools
