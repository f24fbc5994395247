// freefloat-buscheck's program (tools/buscheck/buscheck_cli.cpp) with a bus-file loader of the test's
// own, which hands out hand-built layouts: the exit codes, the problems printed, the header written.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "buscheck_cli.hpp"
#include "bus_layouts.hpp"
#include "ff/tools/description/bus_check.hpp"
#include "ff/tools/run/exit_code.hpp"

namespace fd = ff::description;

namespace {

const std::string kEdsDir = FF_EDS_DIR;

// "good.yaml": the paper layout; "twice.yaml": joint2 on node-id 1; anything else does not load.
bool fake_loader(const std::string& path, int joints, fd::BusLayout& out, std::string& error) {
  if (path == "good.yaml" || path == "twice.yaml") {
    out = ff::test::paper_bus_layout(joints, kEdsDir);
    out.source = path;
    if (path == "twice.yaml") out.buses[0].nodes[1].id = 1;
    return true;
  }
  error = path + ": cannot open the file";
  return false;
}

struct Result {
  int code;
  std::string out;
  std::string err;
};

Result run(std::vector<std::string> args) {
  args.insert(args.begin(), "freefloat-buscheck");
  std::vector<const char*> argv;
  for (const std::string& a : args) argv.push_back(a.c_str());
  std::ostringstream out;
  std::ostringstream err;
  const int code = ff::tools::buscheck_main(static_cast<int>(argv.size()), argv.data(), fake_loader, out, err);
  return {code, out.str(), err.str()};
}

TEST(BuscheckCli, AGoodLayoutPassesAndItsHeaderIsTheGenerators) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("ff-buscheck-cli-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string header = (dir / "startup_paper3_torque.hpp").string();
  const Result r = run({"good.yaml", "--joints", "3", "--mode", "torque", "--generate", header});
  EXPECT_EQ(r.code, ff::tools::kExitOk) << r.err;
  EXPECT_NE(r.out.find("good.yaml: ok (1 bus(es), 4 nodes, torque input)"), std::string::npos) << r.out;
  std::ifstream in(header);
  std::ostringstream text;
  text << in.rdbuf();
  fd::BusLayout l = ff::test::paper_bus_layout(3, kEdsDir);
  l.source = "good.yaml";
  EXPECT_EQ(text.str(), fd::startup_table_header(l, 3, fd::StartupOptions{ff::hal::CommandMode::kTorque}, "paper3_torque"));
  EXPECT_EQ(run({"good.yaml", "--joints", "3", "--mode", "velocity", "--generate", (dir / "no" / "x.hpp").string()}).code,
            ff::tools::kExitRunFailed);
  std::filesystem::remove_all(dir);
}

TEST(BuscheckCli, ProblemsAndBadInputExitTwo) {
  const Result twice = run({"twice.yaml", "--joints", "3", "--mode", "velocity"});
  EXPECT_EQ(twice.code, ff::tools::kExitBadInput);
  EXPECT_NE(twice.err.find("twice.yaml: node-id 1 is used twice"), std::string::npos) << twice.err;
  const Result missing = run({"missing.yaml", "--joints", "3", "--mode", "velocity"});
  EXPECT_EQ(missing.code, ff::tools::kExitBadInput);
  EXPECT_EQ(missing.err, "missing.yaml: cannot open the file\n");
  EXPECT_EQ(run({"good.yaml", "--joints", "3", "--mode", "position"}).code, ff::tools::kExitBadInput);
  EXPECT_EQ(run({"good.yaml", "--mode", "velocity"}).code, ff::tools::kExitBadInput);
  EXPECT_EQ(run({"--help"}).code, ff::tools::kExitOk);
}

}  // namespace
