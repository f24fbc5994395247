#pragma once
// Bus layouts built by hand for the EDS and bus-check tests: the layout of the paper runs (one
// classic bus can0, joint i on node i + 1, the navigation node on 32), with the EDS files of sim/eds.
#include <string>

#include "ff/tools/description/bus_layout.hpp"

namespace ff::test {

inline description::BusLayout paper_bus_layout(int joints, const std::string& eds_dir) {
  description::BusLayout l;
  l.source = "default";
  description::BusSpec bus;
  bus.name = "can0";
  for (int j = 0; j < joints; ++j)
    bus.nodes.push_back({static_cast<std::uint8_t>(1 + j), description::NodeRole::kJoint, j, eds_dir + "/cia402_drive.eds"});
  bus.nodes.push_back({32, description::NodeRole::kNavigation, -1, eds_dir + "/navigation_node.eds"});
  l.buses.push_back(bus);
  return l;
}

}  // namespace ff::test
