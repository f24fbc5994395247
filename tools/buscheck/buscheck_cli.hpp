#pragma once
// freefloat-buscheck: the offline check of a bus file against its nodes' EDS files, and the
// master's start-up SDO table of that layout as a C++ header (ff/tools/description/bus_check.hpp).
//
//   freefloat-buscheck BUSFILE --joints N --mode torque|velocity [--generate OUT.hpp] [--namespace NAME]
//
// Prints every problem found, one per line, and "BUSFILE: ok (...)" when there is none. With
// --generate it writes the header (namespace ff::generated::NAME, NAME by default the file's stem
// without a "startup_" prefix) only when the layout passes.
// Exit codes (tools/run/include/ff/tools/run/exit_code.hpp): 0 the layout passes (and the header is
// written); 2 bad input: the command line, a bus file that does not load, or a layout with
// problems; 1 the header could not be written.
#include <functional>
#include <ostream>
#include <string>

#include "ff/tools/description/bus_layout.hpp"

namespace ff::tools {

using BusLayoutLoader = std::function<bool(const std::string& path, int joints, description::BusLayout& out,
                                           std::string& error)>;

// The whole program, with the loader of the bus file and the output streams given (main() passes
// description::load_bus_layout, std::cout and std::cerr).
int buscheck_main(int argc, const char* const* argv, const BusLayoutLoader& load, std::ostream& out, std::ostream& err);

}  // namespace ff::tools
