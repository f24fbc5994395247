#include "ff/sim/drives/bus_plant.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace ff::sim {

namespace co = hal::canopen;

BusPlant::BusPlant(Plant plant, std::span<hal::CanPort* const> joint_ports, hal::CanPort& nav_port,
                   BusPlantConfig config)
    : plant_(std::move(plant)), config_(std::move(config)) {
  const int n = plant_.dynamics().joint_count();
  if (static_cast<int>(joint_ports.size()) != n)
    throw std::invalid_argument("BusPlant: " + std::to_string(joint_ports.size()) + " joint ports for " +
                                std::to_string(n) + " joints");
  if (!config_.drives.empty() && static_cast<int>(config_.drives.size()) != n)
    throw std::invalid_argument("BusPlant: drives must be empty or hold one config per joint");
  if (!(config_.cycle_s > 0.0)) throw std::invalid_argument("BusPlant: cycle_s must be > 0");
  const DriveKind configured = plant_.drive_kind();
  velocity_kind_ = config_.velocity_drive.value_or(configured == DriveKind::kTorque ? DriveKind::kVelocityIdeal : configured);
  if (velocity_kind_ == DriveKind::kTorque)
    throw std::invalid_argument("BusPlant: velocity_drive must be kVelocityIdeal or kVelocityPi");
  silent_.assign(static_cast<std::size_t>(n), false);
  for (const int j : config_.silent_joints) {
    if (j < 0 || j >= n) throw std::invalid_argument("BusPlant: silent joint " + std::to_string(j) + " out of range");
    silent_[static_cast<std::size_t>(j)] = true;
  }
  std::vector<FaultSlot> slots;
  const std::vector<std::vector<FaultSpec>> port_faults = sort_faults(n, slots);
  make_drives(joint_ports, port_faults);
  make_nav(nav_port, port_faults[static_cast<std::size_t>(n)]);
  for (const FaultSlot& sl : slots) {
    if (!sl.on_port) {
      log_slots_.push_back({nullptr, sl.index});
    } else {
      log_slots_.push_back({sl.node == static_cast<std::size_t>(n) ? nav_faulty_.get() : joint_faulty_[sl.node].get(),
                            sl.index});
    }
  }
  plant_.set_drive_kind(DriveKind::kTorque);  // torque off until every drive is enabled
  command_ = Eigen::VectorXd::Zero(n);
}

std::vector<std::vector<FaultSpec>> BusPlant::sort_faults(int n, std::vector<FaultSlot>& slots) {
  // The faults: those on a node's frames go to its FaultyPort, the others stay here.
  const auto nn = static_cast<std::size_t>(n);
  std::vector<std::vector<FaultSpec>> port_faults(nn + 1);  // [n]: the navigation node
  for (std::size_t k = 0; k < config_.faults.size(); ++k) {
    const FaultSpec& f = config_.faults[k];
    if (is_controller_fault(f.type)) continue;
    const std::string what = "BusPlant: faults[" + std::to_string(k) + "] (" + to_string(f.type) + ")";
    std::string key, problem;
    if (!validate_fault(f, key, problem)) throw std::invalid_argument(what + ": " + key + ": " + problem);
    if (f.target == FaultTarget::kJoint && f.joint >= n)
      throw std::invalid_argument(what + ": node: joint" + std::to_string(f.joint + 1) + " does not exist (" +
                                  std::to_string(n) + " joints)");
    const std::size_t node = f.target == FaultTarget::kJoint ? static_cast<std::size_t>(f.joint) : nn;
    if (is_frame_fault(f.type) || f.type == FaultType::kNodeDeath || f.type == FaultType::kNavDropout) {
      slots.push_back({true, node, port_faults[node].size()});
      port_faults[node].push_back(f);
    } else {
      slots.push_back({false, node, plant_faults_.size()});
      PlantFault pf;
      pf.record.spec = f;
      plant_faults_.push_back(pf);
    }
  }
  return port_faults;
}

void BusPlant::make_drives(std::span<hal::CanPort* const> joint_ports,
                           const std::vector<std::vector<FaultSpec>>& port_faults) {
  const int n = static_cast<int>(joint_ports.size());
  joint_faulty_.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    hal::CanPort* port = joint_ports[static_cast<std::size_t>(i)];
    if (port == nullptr) throw std::invalid_argument("BusPlant: null joint port");
    if (!port_faults[static_cast<std::size_t>(i)].empty()) {
      auto& fp = joint_faulty_[static_cast<std::size_t>(i)];
      fp = std::make_unique<FaultyPort>(*port, port_faults[static_cast<std::size_t>(i)]);
      port = fp.get();
    }
    Cia402DriveConfig dc;
    if (config_.drives.empty()) {
      dc.node_id = static_cast<std::uint8_t>(co::kFirstJointNode + i);
      dc.identity.serial = static_cast<std::uint32_t>(i + 1);
    } else {
      dc = config_.drives[static_cast<std::size_t>(i)];
    }
    if (!(dc.brake_damping_nms >= 0.0) || !std::isfinite(dc.brake_damping_nms))
      throw std::invalid_argument("BusPlant: drives[" + std::to_string(i) + "].brake_damping_nms must be finite and >= 0");
    drives_.push_back(std::make_unique<Cia402Drive>(*port, dc));
  }
}

void BusPlant::make_nav(hal::CanPort& nav_port, const std::vector<FaultSpec>& faults) {
  hal::CanPort* nav = &nav_port;
  if (!faults.empty()) {
    nav_faulty_ = std::make_unique<FaultyPort>(nav_port, faults);
    nav = nav_faulty_.get();
  }
  nav_ = std::make_unique<NavigationSensor>(*nav, config_.nav);
}

hal::BaseNavState BusPlant::nav_state(const PlantState& st, std::uint64_t stamp_ns) {
  hal::BaseNavState nav;
  for (int i = 0; i < 3; ++i) {
    const auto u = static_cast<std::size_t>(i);
    nav.position_m[u] = st.base_position(i);
    nav.velocity_m_s[u] = st.base_velocity(i);
    nav.angular_velocity_rad_s[u] = st.base_angular_velocity(i);
  }
  nav.attitude_wxyz = {st.base_attitude.w(), st.base_attitude.x(), st.base_attitude.y(), st.base_attitude.z()};
  nav.stamp_ns = stamp_ns;
  nav.health = hal::NavHealth::kOk;
  return nav;
}

void BusPlant::boot(std::uint64_t now_ns) {
  const PlantState& st = plant_.state();
  for (std::size_t i = 0; i < drives_.size(); ++i) {
    if (silent_[i]) continue;
    drives_[i]->boot(now_ns);
    const auto k = static_cast<Eigen::Index>(i);
    drives_[i]->publish(JointSample{st.q(k), st.dq(k), 0.0}, now_ns);  // no SYNC yet: measurement only
  }
  if (!config_.silent_nav) nav_->boot(now_ns);
}

bool BusPlant::poll(std::uint64_t now_ns) {
  bool any = false;
  bool all = true;
  for (std::size_t i = 0; i < drives_.size(); ++i) {
    if (!drives_[i]->booted()) continue;
    const bool s = drives_[i]->process_rx(now_ns);
    if (s && joint_faulty_[i]) joint_faulty_[i]->begin_cycle(now_ns);
    any = any || s;
    all = all && s;
  }
  if (nav_->booted()) {
    const bool s = nav_->process_rx(now_ns);
    if (s && nav_faulty_) nav_faulty_->begin_cycle(now_ns);
    any = any || s;
    all = all && s;
  }
  if (!any) {
    tick(now_ns);
    end_cycles();
    return false;
  }
  if (!all) ++stats_.sync_mismatches;
  ++stats_.syncs;
  if (first_sync_done_) advance();
  first_sync_done_ = true;
  apply_faults(now_ns);
  publish(now_ns);
  tick(now_ns);
  end_cycles();
  return true;
}

void BusPlant::advance_unsynchronised(std::uint64_t now_ns) {
  if (!first_sync_done_) return;
  advance();
  publish_drives(now_ns);
  ++stats_.unsynchronised_cycles;
}

void BusPlant::end_cycles() {
  for (auto& p : joint_faulty_)
    if (p) p->end_cycle();
  if (nav_faulty_) nav_faulty_->end_cycle();
}

void BusPlant::start_faults(std::uint64_t t0_ns) {
  if (faults_started_) return;
  faults_started_ = true;
  faults_t0_ns_ = t0_ns;
  for (auto& p : joint_faulty_)
    if (p) p->start(t0_ns);
  if (nav_faulty_) nav_faulty_->start(t0_ns);
}

std::uint64_t BusPlant::plant_fault_frames(const PlantFault& pf) const {
  if (pf.record.spec.type == FaultType::kStuckEncoder)
    return drives_[static_cast<std::size_t>(pf.record.spec.joint)]->counters().tpdos - pf.frames_before;
  if (pf.record.spec.type == FaultType::kNavNan) return nav_->frames_sent() - pf.frames_before;
  return 0;
}

void BusPlant::apply_faults(std::uint64_t now_ns) {
  // A dead node's brake holds.
  for (std::size_t i = 0; i < drives_.size(); ++i)
    drives_[i]->hold_brake(joint_faulty_[i] != nullptr && joint_faulty_[i]->node_death_active());
  if (!faults_started_) return;
  for (PlantFault& pf : plant_faults_) {
    FaultRecord& r = pf.record;
    const FaultSpec& f = r.spec;
    Cia402Drive* drive = f.target == FaultTarget::kJoint ? drives_[static_cast<std::size_t>(f.joint)].get() : nullptr;
    if (!r.started && now_ns >= faults_t0_ns_ + fault_start_ns(f)) {
      r.started = true;
      r.start_ns = now_ns;
      pf.active = true;
      switch (f.type) {
        case FaultType::kStuckEncoder:
          pf.frames_before = drive->counters().tpdos;
          drive->set_stuck_encoder(true);
          break;
        case FaultType::kDriveFault: drive->inject_fault(f.emcy_code, f.duration_s > 0.0); break;
        case FaultType::kLeaveOperation: drive->leave_operation(); break;
        case FaultType::kNavNan: pf.frames_before = nav_->frames_sent(); break;
        default: break;
      }
    }
    const std::uint64_t end = fault_end_ns(f);
    if (pf.active && end != 0 && now_ns >= faults_t0_ns_ + end) {
      r.frames = plant_fault_frames(pf);
      pf.active = false;
      r.ended = true;
      r.end_ns = now_ns;
      if (f.type == FaultType::kStuckEncoder) drive->set_stuck_encoder(false);
      if (f.type == FaultType::kDriveFault) drive->clear_fault_condition();
    }
  }
}

bool BusPlant::nav_nan_active() const {
  for (const PlantFault& pf : plant_faults_)
    if (pf.active && pf.record.spec.type == FaultType::kNavNan) return true;
  return false;
}

std::vector<FaultRecord> BusPlant::fault_log() const {
  std::vector<FaultRecord> out;
  for (const LogSlot& sl : log_slots_) {
    if (sl.port != nullptr) {
      out.push_back(sl.port->records()[sl.index]);
    } else {
      const PlantFault& pf = plant_faults_[sl.index];
      out.push_back(pf.record);
      if (pf.active) out.back().frames = plant_fault_frames(pf);
    }
  }
  return out;
}

void BusPlant::advance() {
  const auto n = static_cast<Eigen::Index>(drives_.size());
  Eigen::Index velocity = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const JointDemand d = drives_[static_cast<std::size_t>(i)]->demand();
    if (d.kind == JointDemandKind::kVelocity) ++velocity;
  }
  if (velocity == n && n > 0) {
    for (Eigen::Index i = 0; i < n; ++i) command_(i) = drives_[static_cast<std::size_t>(i)]->demand().value;
    plant_.set_drive_kind(velocity_kind_);
    ++stats_.velocity_cycles;
  } else {
    for (Eigen::Index i = 0; i < n; ++i) {
      const JointDemand d = drives_[static_cast<std::size_t>(i)]->demand();
      command_(i) = d.kind == JointDemandKind::kTorque ? d.value : 0.0;
    }
    if (velocity > 0) ++stats_.mixed_cycles;
    plant_.set_drive_kind(DriveKind::kTorque);
    ++stats_.torque_cycles;
  }
  plant_.advance(config_.cycle_s, command_);
  ++stats_.advances;
}

void BusPlant::publish_drives(std::uint64_t now_ns) {
  const PlantState& st = plant_.state();
  const Eigen::VectorXd& tau = plant_.applied_torque();
  for (std::size_t i = 0; i < drives_.size(); ++i) {
    if (!drives_[i]->booted()) continue;
    const auto k = static_cast<Eigen::Index>(i);
    drives_[i]->publish(JointSample{st.q(k), st.dq(k), tau.size() == st.q.size() ? tau(k) : 0.0}, now_ns);
  }
}

void BusPlant::publish(std::uint64_t now_ns) {
  publish_drives(now_ns);
  const PlantState& st = plant_.state();
  if (nav_->booted()) {
    hal::BaseNavState nav = nav_state(st, now_ns);
    if (nav_nan_active()) {  // the nav_nan fault: the solution is NaN, the node encodes what it has
      const double nan = std::numeric_limits<double>::quiet_NaN();
      nav.position_m = {nan, nan, nan};
      nav.velocity_m_s = {nan, nan, nan};
      nav.angular_velocity_rad_s = {nan, nan, nan};
      nav.attitude_wxyz = {nan, nan, nan, nan};
    }
    nav_->publish(nav, now_ns);
  }
}

void BusPlant::tick(std::uint64_t now_ns) {
  for (auto& d : drives_) d->tick(now_ns);
  nav_->tick(now_ns);
}

}  // namespace ff::sim
