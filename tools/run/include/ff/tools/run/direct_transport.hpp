#pragma once
// The transport without a bus: the controller application on the in-process lockstep port, the
// plant's state published on it as every joint's and the navigation sample of the frame. The
// reference run (`--bus direct`), the singularity study, the real-time loop against the plant
// thread and the benchmarks all run the firmware through this one loop body. Host code.
#include <cstdint>
#include <span>

#include <Eigen/Core>

#include "ff/firmware/app/controller.hpp"
#include "ff/hal/sim/lockstep_port.hpp"
#include "ff/sim/dynamics/plant.hpp"
#include "ff/tools/run/setup.hpp"

namespace ff::tools {

template <int N>
class DirectTransport {
 public:
  DirectTransport(const model::ModelParams<N>& params, const app::ControllerConfig<N>& config,
                  executive::PhaseObserver* observer = nullptr)
      : port_(N), controller_(params, config, executive::Ports{&port_, &port_, nullptr, nullptr, nullptr, observer}) {}

  [[nodiscard]] executive::ExecutiveStatus init() { return controller_.init(); }

  // One frame at t_ns on the measurements already published on port().
  void cycle(std::uint64_t t_ns) {
    controller_.begin_cycle(t_ns);
    controller_.receive();
    controller_.compute();
  }
  // One frame at t_ns on the plant's state at that time.
  void cycle(const sim::Plant& plant, std::uint64_t t_ns) {
    publish_to_port(port_, plant, t_ns);
    cycle(t_ns);
  }
  // The command the port holds (the last one written), into `out` (resized to N).
  void command(Eigen::VectorXd& out) const {
    out.resize(N);
    const std::span<const double> c = port_.command();
    for (int i = 0; i < N; ++i) out(i) = c[static_cast<std::size_t>(i)];
  }

  [[nodiscard]] hal::sim::LockstepPort& port() { return port_; }
  [[nodiscard]] const hal::sim::LockstepPort& port() const { return port_; }
  [[nodiscard]] app::Controller<N>& controller() { return controller_; }
  [[nodiscard]] const app::Controller<N>& controller() const { return controller_; }
  [[nodiscard]] const executive::Executive<N>& executive() const { return controller_.executive(); }

 private:
  hal::sim::LockstepPort port_;
  app::Controller<N> controller_;
};

}  // namespace ff::tools
