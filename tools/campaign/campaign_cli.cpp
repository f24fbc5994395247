// freefloat campaign plan | run | report | rerun | slurm.
#include "ff/tools/campaign/campaign_cli.hpp"

#include <unistd.h>

#include <climits>
#include <cstdio>
#include <string>

#include "ff/tools/campaign/engine.hpp"
#include "ff/tools/campaign/slurm.hpp"
#include "ff/tools/run/exit_code.hpp"

namespace ff::campaign {
namespace {

using tools::kExitBadInput;
using tools::kExitOk;
using tools::kExitRunFailed;

std::string self_exe() {
  char self[PATH_MAX] = {};
  const ssize_t len = ::readlink("/proc/self/exe", self, sizeof self - 1);
  return len > 0 ? std::string(self, static_cast<std::size_t>(len)) : std::string("freefloat");
}

int fail(const std::string& error, int code = kExitBadInput) {
  std::fprintf(stderr, "freefloat: error: campaign: %s\n", error.c_str());
  return code;
}

int plan_command(const CampaignArgs& a) {
  std::string error;
  if (!plan_directory(a.campaign, a.runs, a.seed, a.dir, a.force, error)) return fail(error);
  Planned p;
  if (!load_directory(a.dir, p, error)) return fail(error);
  std::printf("planned %s: %llu runs x %zu modes, %zu parameters (%s sampling), seed %llu: %s/runs.csv\n",
              p.campaign.name.c_str(), static_cast<unsigned long long>(a.runs), p.campaign.modes.size(),
              p.campaign.parameters.size(), p.campaign.latin_hypercube ? "latin hypercube" : "random",
              static_cast<unsigned long long>(a.seed), a.dir.c_str());
  return kExitOk;
}

bool parse_shard(const std::string& text, int& shard, int& shards) {
  const std::size_t slash = text.find('/');
  if (slash == std::string::npos) return false;
  char* end = nullptr;
  shard = static_cast<int>(std::strtol(text.c_str(), &end, 10));
  if (end != text.c_str() + slash) return false;
  shards = static_cast<int>(std::strtol(text.c_str() + slash + 1, &end, 10));
  return *end == '\0' && shards >= 1 && shard >= 0 && shard < shards;
}

int run_command(const CampaignArgs& a) {
  ShardOptions o;
  if (!parse_shard(a.shard, o.shard, o.shards))
    return fail("--shard " + a.shard + ": must be i/k with 0 <= i < k (e.g. 0/1, 2/8)");
  o.jobs = a.jobs > 0 ? a.jobs : static_cast<int>(std::max(1L, ::sysconf(_SC_NPROCESSORS_ONLN)));
  o.logs = a.logs;
  o.timeout_s = a.timeout_s;
  ShardStats st;
  std::string error;
  if (!run_shard(a.dir, o, st, error)) return fail(error, st.runs == 0 ? kExitBadInput : kExitRunFailed);
  std::printf("shard %d/%d of %s: %llu runs, %llu done before, %llu run now in %.2f s on %d workers (%.1f runs/s)%s%s\n",
              o.shard, o.shards, a.dir.c_str(), static_cast<unsigned long long>(st.runs),
              static_cast<unsigned long long>(st.already_done), static_cast<unsigned long long>(st.ran), st.elapsed_s,
              o.jobs, st.elapsed_s > 0 ? static_cast<double>(st.ran) / st.elapsed_s : 0.0,
              st.lost > 0 ? (", " + std::to_string(st.lost) + " lost (crashed or timeout rows)").c_str() : "",
              st.interrupted ? "; interrupted: run it again to finish the shard" : "");
  return st.interrupted ? kExitRunFailed : kExitOk;
}

int report_command(const CampaignArgs& a) {
  const char* env = std::getenv("FF_CAMPAIGN_REPORT");
  const std::string script = env != nullptr ? env : FF_CAMPAIGN_REPORT_SCRIPT;
  // Debian's python3, where python3-matplotlib and python3-yaml are (not a python3 of the PATH).
  const char* python_env = std::getenv("FF_PYTHON");
  const std::string python = python_env != nullptr ? python_env : "/usr/bin/python3";
  std::fflush(nullptr);
  ::execl(python.c_str(), python.c_str(), script.c_str(), a.dir.c_str(), static_cast<char*>(nullptr));
  return fail("cannot start " + python + " " + script + " (it writes the report)", kExitRunFailed);
}

int rerun_command(const CampaignArgs& a) {
  bool found = false, same = false;
  std::string differences, error;
  if (!rerun(a.dir, a.index, a.out, a.force, found, same, differences, error)) return fail(error);
  if (!found) {
    std::printf("rerun %llu: %s/result.csv written; results.csv does not hold this run yet, nothing to compare\n",
                static_cast<unsigned long long>(a.index), a.out.c_str());
    return kExitOk;
  }
  if (same) {
    std::printf("rerun %llu: %s/result.csv equals its rows of %s/results.csv exactly\n",
                static_cast<unsigned long long>(a.index), a.out.c_str(), a.dir.c_str());
    return kExitOk;
  }
  std::printf("rerun %llu: DIFFERS from %s/results.csv:\n%s", static_cast<unsigned long long>(a.index), a.dir.c_str(),
              differences.c_str());
  return kExitRunFailed;
}

int slurm_command(const CampaignArgs& a) {
  Planned p;
  std::string error;
  if (!load_directory(a.dir, p, error)) return fail(error);
  SlurmOptions o;
  o.shards = a.shards;
  o.jobs = a.jobs > 0 ? a.jobs : 1;
  o.partition = a.partition;
  o.time_limit = a.time_limit;
  o.freefloat = self_exe();
  std::string array, report;
  if (!write_slurm_scripts(a.dir, p.campaign.name, o, array, report, error)) return fail(error);
  std::printf("wrote %s (%d array tasks, %d workers each) and %s\n", array.c_str(), o.shards, o.jobs, report.c_str());
  if (!a.submit) {
    std::printf("submit with:\n  id=$(sbatch --parsable %s)\n  sbatch --dependency=afterok:$id %s\n", array.c_str(),
                report.c_str());
    return kExitOk;
  }
  std::string array_id, report_id;
  if (!submit_slurm(array, report, array_id, report_id, error)) return fail(error, kExitRunFailed);
  std::printf("submitted array job %s and report job %s\n", array_id.c_str(), report_id.c_str());
  return kExitOk;
}

}  // namespace

CLI::App* add_campaign(CLI::App& app, CampaignArgs& a) {
  CLI::App* c = app.add_subcommand("campaign", "Monte Carlo dispersion campaigns: plan, run, report, rerun, slurm");
  c->footer(std::string("Parameters a campaign file may disperse:\n") + parameter_help());
  c->require_subcommand(1);
  CLI::App* plan = c->add_subcommand("plan", "draw every run's parameters into DIR/runs.csv");
  plan->add_option("campaign", a.campaign, "campaign YAML file")->required()->check(CLI::ExistingFile);
  plan->add_option("--runs", a.runs, "number of runs")->required()->check(CLI::Range(1, 10000000));
  plan->add_option("--seed", a.seed, "campaign seed")->required();
  plan->add_option("--out", a.dir, "the campaign directory")->required();
  plan->add_flag("--force", a.force, "plan anew into a directory that holds a plan (its results are removed)");
  CLI::App* run = c->add_subcommand("run", "run the runs of a shard, J at a time, appending to DIR/results.csv");
  run->add_option("dir", a.dir, "the campaign directory")->required();
  run->add_option("--shard", a.shard, "i/k: the runs whose index % k == i (default 0/1: all)");
  run->add_option("--jobs", a.jobs, "workers at a time (default: every core)")->check(CLI::Range(1, 1024));
  run->add_flag("--logs", a.logs, "also write each run's full 1 kHz log into DIR/logs/INDEX-MODE");
  run->add_option("--timeout", a.timeout_s, "stop a run after this many seconds (recorded as timeout)")
      ->check(CLI::Range(1, 86400));
  CLI::App* report = c->add_subcommand("report", "pass/fail, percentiles, worst runs and figures: DIR/report.md");
  report->add_option("dir", a.dir, "the campaign directory")->required();
  CLI::App* rerun = c->add_subcommand("rerun", "run one run again with its full log, and compare with its results row");
  rerun->add_option("dir", a.dir, "the campaign directory")->required();
  rerun->add_option("index", a.index, "the run's index")->required();
  rerun->add_option("--out", a.out, "output directory")->required();
  rerun->add_flag("--force", a.force, "overwrite a run already in --out");
  CLI::App* slurm = c->add_subcommand("slurm", "write (and --submit) a Slurm job array of shards and a report job");
  slurm->add_option("dir", a.dir, "the campaign directory")->required();
  slurm->add_option("--shards", a.shards, "array tasks, one shard each")->required()->check(CLI::Range(1, 100000));
  slurm->add_option("--partition", a.partition, "Slurm partition (default: the cluster's)");
  slurm->add_option("--jobs", a.jobs, "workers per shard, its --cpus-per-task (default 1)")->check(CLI::Range(1, 1024));
  slurm->add_option("--time", a.time_limit, "sbatch --time of each task");
  slurm->add_flag("--submit", a.submit, "submit them with sbatch");
  a.plan = plan;
  a.run = run;
  a.report = report;
  a.rerun = rerun;
  a.slurm = slurm;
  return c;
}

int campaign_command(const CampaignArgs& a) {
  if (*a.plan) return plan_command(a);
  if (*a.run) return run_command(a);
  if (*a.report) return report_command(a);
  if (*a.rerun) return rerun_command(a);
  if (*a.slurm) return slurm_command(a);
  return kExitBadInput;
}

}  // namespace ff::campaign
