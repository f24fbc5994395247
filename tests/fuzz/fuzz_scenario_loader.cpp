// The scenario YAML loader of tools/description: arbitrary bytes as a scenario file, next to the
// repository's two robots (robots/paper_planar.urdf, robots/arm7_satellite.urdf, as the seeds
// from sim/scenarios name them).
// Properties: load_scenario() returns true with a scenario that satisfies every rule it documents
// (finite numbers, positive periods and gains, T a whole multiple of T1 and T1 of the physics
// step, one value per joint, a unit attitude quaternion, ...), or false with an error that names
// the file ("<file>: ..."); it never crashes, hangs or throws.
#include <cmath>
#include <string>
#include <vector>

#include "ff/tools/description/scenario.hpp"
#include "fuzz_common.hpp"

namespace d = ff::description;

#ifndef FF_SOURCE_DIR
#error "FF_SOURCE_DIR must name the repository (robots are copied from sim/robots)"
#endif

namespace {

const std::filesystem::path& scenario_path() {
  static const std::filesystem::path p = [] {
    const auto& dir = ff::fuzz::scratch_dir();
    std::filesystem::create_directories(dir / "robots");
    std::filesystem::create_directories(dir / "scenarios");
    for (const char* r : {"paper_planar.urdf", "arm7_satellite.urdf"}) {
      std::filesystem::copy_file(std::filesystem::path(FF_SOURCE_DIR) / "sim/robots" / r, dir / "robots" / r,
                                 std::filesystem::copy_options::overwrite_existing);
    }
    return dir / "scenarios" / "scenario.yaml";
  }();
  return p;
}

bool finite3(const std::array<double, 3>& a) { return std::isfinite(a[0]) && std::isfinite(a[1]) && std::isfinite(a[2]); }

bool whole(double a, double b) {
  const double r = a / b;
  return std::isfinite(r) && std::abs(r - std::round(r)) <= 1e-9 * std::round(r) && std::round(r) >= 1.0;
}

// The plant dispersions: friction per joint (or none), >= 0; the navigation error model finite with
// densities >= 0; the bus jitter within one inner period; no plant robot from YAML.
void check_dispersions(const d::Scenario& s) {
  const std::size_t n = s.robot.joints.size();
  for (const std::vector<double>* f : {&s.drives.friction_viscous, &s.drives.friction_coulomb}) {
    FF_PROPERTY(f->empty() || f->size() == n, "friction size");
    for (const double v : *f) FF_PROPERTY(v >= 0 && std::isfinite(v), "friction");
  }
  const double vs = s.drives.friction_velocity_scale;
  FF_PROPERTY(vs > 0 && std::isfinite(vs), "friction_velocity_scale");
  const d::NavigationErrorSpec& e = s.navigation;
  FF_PROPERTY(finite3(e.position_bias) && finite3(e.attitude_bias) && finite3(e.velocity_bias) &&
                  finite3(e.angular_velocity_bias),
              "non-finite navigation bias");
  for (const double v : {e.position_noise_density, e.attitude_noise_density, e.velocity_noise_density,
                         e.angular_velocity_noise_density})
    FF_PROPERTY(v >= 0 && std::isfinite(v), "navigation noise density");
  FF_PROPERTY(s.bus_jitter_s >= 0 && s.bus_jitter_s <= s.rates.inner_period, "bus_jitter_us");
  FF_PROPERTY(!s.plant_robot, "a plant robot from YAML");
}

void check(const d::Scenario& s) {
  const std::size_t n = s.robot.joints.size();
  FF_PROPERTY(n >= 1, "a scenario without joints");
  FF_PROPERTY(s.initial.q.size() == n && s.initial.dq.size() == n, "q/dq sizes differ from the joint count");
  for (std::size_t i = 0; i < n; ++i)
    FF_PROPERTY(std::isfinite(s.initial.q[i]) && std::isfinite(s.initial.dq[i]), "non-finite q or dq");
  FF_PROPERTY(finite3(s.initial.base_position), "non-finite base position");
  const auto& q = s.initial.base_attitude_wxyz;
  const double qn = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  FF_PROPERTY(std::abs(qn - 1.0) < 1e-9, "base attitude not a unit quaternion: norm " + std::to_string(qn));
  if (s.initial.base_velocity) FF_PROPERTY(finite3(*s.initial.base_velocity), "non-finite base velocity");
  if (s.initial.base_angular_velocity) FF_PROPERTY(finite3(*s.initial.base_angular_velocity), "non-finite base rate");
  FF_PROPERTY(finite3(s.path.displacement) && s.path.duration > 0.0 && std::isfinite(s.path.duration), "bad path");
  FF_PROPERTY(s.path.orientation == "hold" || s.path.orientation == "slerp", "orientation " + s.path.orientation);
  if (s.path.orientation == "slerp") {
    const auto& a = s.path.rotation_axis;
    FF_PROPERTY(std::abs(std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]) - 1.0) < 1e-9, "rotation axis not unit");
    FF_PROPERTY(std::isfinite(s.path.rotation_angle), "non-finite rotation angle");
  }
  const d::GainSpec& g = s.gains;
  FF_PROPERTY(g.kp > 0 && g.ko > 0 && std::isfinite(g.kp) && std::isfinite(g.ko), "kp/ko");
  for (std::size_t i = 0; i < 3; ++i)
    FF_PROPERTY(g.k_lv[i] > 0 && g.k_av[i] > 0 && std::isfinite(g.k_lv[i]) && std::isfinite(g.k_av[i]), "k_lv/k_av");
  FF_PROPERTY(g.alpha_l >= 0 && g.alpha_a >= 0 && std::isfinite(g.alpha_l) && std::isfinite(g.alpha_a), "alpha");
  FF_PROPERTY(g.beta_l >= 0 && g.beta_l <= 1 && g.beta_a >= 0 && g.beta_a <= 1, "beta");
  const d::RateSpec& r = s.rates;
  FF_PROPERTY(r.outer_period > 0 && r.inner_period > 0 && r.physics_dt > 0, "rates");
  FF_PROPERTY(whole(r.outer_period, r.inner_period) && whole(r.inner_period, r.physics_dt),
              "rates not whole multiples: " + std::to_string(r.outer_period) + " " + std::to_string(r.inner_period) +
                  " " + std::to_string(r.physics_dt));
  FF_PROPERTY(s.drives.torque_limit.size() == n, "torque_limit size");
  for (const double t : s.drives.torque_limit) FF_PROPERTY(t > 0 && std::isfinite(t), "torque_limit");
  if (s.drives.velocity_drive == d::VelocityDrive::kPi)
    FF_PROPERTY(s.drives.pi_kp.size() == n && s.drives.pi_ki.size() == n, "PI gains missing");
  for (const double k : s.drives.pi_kp) FF_PROPERTY(k > 0 && std::isfinite(k), "pi_kp");
  for (const double k : s.drives.pi_ki) FF_PROPERTY(k >= 0 && std::isfinite(k), "pi_ki");
  FF_PROPERTY(s.duration > 0 && std::isfinite(s.duration), "duration");
  check_dispersions(s);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path& path = scenario_path();
  ff::fuzz::write_file(path, data, size);
  d::Scenario s;
  std::string error;
  const bool ok = d::load_scenario(path.string(), s, error);
  if (ok) {
    FF_PROPERTY(s.source_file == path.string(), "source_file '" + s.source_file + "'");
    check(s);
  } else {
    const std::string prefix = path.string() + ":";
    FF_PROPERTY(error.compare(0, prefix.size(), prefix) == 0 && error.size() > prefix.size() + 1,
                "the error does not name the file: '" + error + "'");
  }
  return 0;
}
