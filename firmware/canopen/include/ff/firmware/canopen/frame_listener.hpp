#pragma once
// What the CANopen master hands on of the frames it reads and does not serve itself: NMT
// commands, SDO requests and RPDOs, which only a node on the bus (the controller's own, app/
// bus_node.hpp) takes. The master reads every port; a listener sees the frames in the order read.
#include "ff/hal/can_port.hpp"

namespace ff::canopen {

class FrameListener {
 public:
  // `bus`: the index of the port the frame came from.
  virtual void on_frame(const hal::CanFrame& f, int bus) = 0;

 protected:
  FrameListener() = default;
  FrameListener(const FrameListener&) = default;
  FrameListener& operator=(const FrameListener&) = default;
  FrameListener(FrameListener&&) = default;
  FrameListener& operator=(FrameListener&&) = default;
  ~FrameListener() = default;
};

}  // namespace ff::canopen
