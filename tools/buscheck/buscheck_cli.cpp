#include "buscheck_cli.hpp"

#include <CLI/CLI.hpp>

#include <filesystem>
#include <fstream>
#include <vector>

#include "ff/tools/description/bus_check.hpp"
#include "ff/tools/run/exit_code.hpp"

namespace ff::tools {
namespace {

struct Args {
  std::string bus_file;
  int joints = 0;
  std::string mode;
  std::string generate;
  std::string name_space;
};

// "build/startup_paper3_velocity.hpp" -> "paper3_velocity"; anything that is not a C++ identifier
// character becomes '_'.
std::string namespace_for(const std::string& out_path) {
  std::string stem = std::filesystem::path(out_path).stem().string();
  if (stem.rfind("startup_", 0) == 0) stem = stem.substr(8);
  for (char& c : stem)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) c = '_';
  if (stem.empty() || std::isdigit(static_cast<unsigned char>(stem.front()))) stem = "t" + stem;
  return stem;
}

int write_header(const Args& a, const description::BusLayout& layout, const description::StartupOptions& options,
                 std::ostream& out, std::ostream& err) {
  const std::string name = a.name_space.empty() ? namespace_for(a.generate) : a.name_space;
  std::ofstream file(a.generate, std::ios::trunc);
  file << description::startup_table_header(layout, a.joints, options, name);
  file.close();
  if (!file) {
    err << a.generate << ": cannot be written\n";
    return kExitRunFailed;
  }
  out << a.generate << ": the start-up SDO table (namespace ff::generated::" << name << ")\n";
  return kExitOk;
}

}  // namespace

int buscheck_main(int argc, const char* const* argv, const BusLayoutLoader& load, std::ostream& out, std::ostream& err) {
  CLI::App app{"Checks a bus file against its nodes' EDS files; writes the master's start-up SDO table"};
  Args a;
  app.add_option("busfile", a.bus_file, "bus file (sim/buses/*.yaml)")->required();
  app.add_option("--joints", a.joints, "the robot's joint count")->required()->check(CLI::Range(1, 32));
  app.add_option("--mode", a.mode, "input mode")->required()->check(CLI::IsMember({"torque", "velocity"}));
  app.add_option("--generate", a.generate, "write the start-up SDO table as a C++ header to this file");
  app.add_option("--namespace", a.name_space, "the header's namespace under ff::generated (default: from the file name)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e, out, err) == 0 ? kExitOk : kExitBadInput;
  }
  description::BusLayout layout;
  std::string error;
  if (!load(a.bus_file, a.joints, layout, error)) {
    err << error << "\n";
    return kExitBadInput;
  }
  const description::StartupOptions options{a.mode == "torque" ? hal::CommandMode::kTorque : hal::CommandMode::kVelocity};
  std::vector<std::string> problems;
  if (!description::check_bus_layout(layout, a.joints, options, problems)) {
    for (const std::string& p : problems) err << a.bus_file << ": " << p << "\n";
    err << a.bus_file << ": " << problems.size() << " problem(s)\n";
    return kExitBadInput;
  }
  std::size_t nodes = 0;
  for (const description::BusSpec& b : layout.buses) nodes += b.nodes.size();
  out << a.bus_file << ": ok (" << layout.buses.size() << " bus(es), " << nodes << " nodes, " << a.mode << " input)\n";
  return a.generate.empty() ? kExitOk : write_header(a, layout, options, out, err);
}

}  // namespace ff::tools
