// freefloat-buscheck BUSFILE --joints N --mode torque|velocity [--generate OUT.hpp] (buscheck_cli.hpp).
#include <iostream>

#include "buscheck_cli.hpp"

int main(int argc, char** argv) {
  return ff::tools::buscheck_main(argc, argv, ff::description::load_bus_layout, std::cout, std::cerr);
}
