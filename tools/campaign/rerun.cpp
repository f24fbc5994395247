// One run of a campaign again, with its full log: the way to look at an odd case.
#include <filesystem>
#include <fstream>
#include <sstream>

#include "ff/tools/campaign/engine.hpp"

namespace ff::campaign {
namespace {

// The row results.csv holds for (index, mode), "" if none.
std::string recorded_row(const std::string& path, std::uint64_t index, const std::string& mode) {
  std::ifstream f(path);
  std::string line;
  const std::string key = std::to_string(index) + "," + mode + ",";
  while (std::getline(f, line))
    if (line.rfind(key, 0) == 0) return line;
  return "";
}

// "column: recorded → now" for every column that differs.
std::string differences_of(const std::string& recorded, const std::string& now) {
  const std::vector<std::string> names = csv_cells(results_header()), a = csv_cells(recorded), b = csv_cells(now);
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i) {
    const std::string x = i < a.size() ? a[i] : "", y = i < b.size() ? b[i] : "";
    if (x != y) out += "  " + names[i] + ": recorded " + x + ", now " + y + "\n";
  }
  return out;
}

}  // namespace

bool rerun(const std::string& dir, std::uint64_t index, const std::string& out_dir, bool force, bool& found, bool& same,
           std::string& differences, std::string& error) {
  Planned p;
  if (!load_directory(dir, p, error)) return false;
  if (index >= p.runs.size()) {
    error = dir + ": has runs 0.." + std::to_string(p.runs.size() - 1) + ", not " + std::to_string(index);
    return false;
  }
  const RunDraw& d = p.runs[index];
  description::Scenario s;
  if (!build_run(p.campaign, d, s, error)) return false;
  std::filesystem::create_directories(out_dir);
  std::ofstream result(out_dir + "/result.csv");
  result << results_header() << "\n";
  found = true;
  same = true;
  for (description::Mode m : p.campaign.modes) {
    tools::RunOptions ro;
    ro.bus = p.campaign.bus;
    ro.mode = m;
    ro.velocity_drive = p.campaign.drive;
    ro.out_dir = p.campaign.modes.size() == 1 ? out_dir : out_dir + "/" + description::to_string(m);
    ro.force = force;
    ro.progress = true;
    const tools::RunResult r = tools::run_scenario(s, ro);
    if (!r.ok && r.summary.frames == 0) {
      error = r.error;
      return false;
    }
    const std::string row = result_row(p.campaign, d, m, s, r);
    result << row << "\n";
    const std::string recorded = recorded_row(dir + "/results.csv", index, description::to_string(m));
    if (recorded.empty()) {
      found = false;
      continue;
    }
    if (recorded != row) {
      same = false;
      differences += std::string(description::to_string(m)) + ":\n" + differences_of(recorded, row);
    }
  }
  result.close();
  if (!result) error = out_dir + "/result.csv: cannot write it";
  return static_cast<bool>(result);
}

}  // namespace ff::campaign
