#include "ff/tools/campaign/slurm.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>

namespace ff::campaign {
namespace {

// A path or word for the shell: single-quoted.
std::string quoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

bool write_script(const std::string& path, const std::string& text, std::string& error) {
  std::ofstream f(path);
  f << text;
  f.close();
  if (!f) {
    error = path + ": cannot write it";
    return false;
  }
  std::filesystem::permissions(path, std::filesystem::perms::owner_exec | std::filesystem::perms::group_exec,
                               std::filesystem::perm_options::add);
  return true;
}

// Runs `command`, its standard output's first line into `out`; false if it fails.
bool run_capture(const std::string& command, std::string& out, std::string& error) {
  FILE* p = ::popen((command + " 2>&1").c_str(), "r");
  if (p == nullptr) {
    error = command + ": cannot start it";
    return false;
  }
  std::string text;
  char buf[256];
  while (std::fgets(buf, sizeof buf, p) != nullptr) text += buf;
  const int status = ::pclose(p);
  out = text.substr(0, text.find('\n'));
  if (status != 0) {
    error = command + " failed: " + text;
    return false;
  }
  return true;
}

}  // namespace

bool write_slurm_scripts(const std::string& dir, const std::string& name, const SlurmOptions& o, std::string& array_script,
                         std::string& report_script, std::string& error) {
  namespace fs = std::filesystem;
  const std::string abs = fs::absolute(dir).lexically_normal().string();
  const std::string slurm_dir = abs + "/slurm";
  std::error_code ec;
  fs::create_directories(slurm_dir, ec);
  std::string common = "#!/bin/bash\n# Written by freefloat campaign slurm; submit with sbatch (or campaign slurm --submit).\n";
  if (!o.partition.empty()) common += "#SBATCH --partition=" + o.partition + "\n";
  if (!o.time_limit.empty()) common += "#SBATCH --time=" + o.time_limit + "\n";
  const std::string jobs = std::to_string(o.jobs), shards = std::to_string(o.shards);
  array_script = slurm_dir + "/array.sbatch";
  report_script = slurm_dir + "/report.sbatch";
  const std::string array = common + "#SBATCH --job-name=ff-" + name + "\n#SBATCH --array=0-" +
                            std::to_string(o.shards - 1) + "\n#SBATCH --ntasks=1\n#SBATCH --cpus-per-task=" + jobs +
                            "\n#SBATCH --output=" + slurm_dir + "/shard-%a.log\n"
                            "# One shard per array task; a task that is requeued resumes where its shard stopped.\n"
                            "exec " + quoted(o.freefloat) + " campaign run " + quoted(abs) +
                            " --shard \"${SLURM_ARRAY_TASK_ID}/" + shards + "\" --jobs " + jobs + "\n";
  const std::string report = common + "#SBATCH --job-name=ff-" + name + "-report\n#SBATCH --ntasks=1\n"
                             "#SBATCH --cpus-per-task=1\n#SBATCH --output=" + slurm_dir + "/report.log\n"
                             "exec " + quoted(o.freefloat) + " campaign report " + quoted(abs) + "\n";
  return write_script(array_script, array, error) && write_script(report_script, report, error);
}

bool submit_slurm(const std::string& array_script, const std::string& report_script, std::string& array_id,
                  std::string& report_id, std::string& error) {
  if (!run_capture("sbatch --parsable " + quoted(array_script), array_id, error)) return false;
  array_id = array_id.substr(0, array_id.find(';'));  // "ID;cluster" on a federation
  if (!run_capture("sbatch --parsable --dependency=afterok:" + array_id + " " + quoted(report_script), report_id, error))
    return false;
  report_id = report_id.substr(0, report_id.find(';'));
  return true;
}

}  // namespace ff::campaign
