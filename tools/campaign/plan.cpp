#include "ff/tools/campaign/plan.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numeric>
#include <sstream>

#include <Eigen/Geometry>

#include "ff/tools/campaign/random.hpp"
#include "ff/tools/campaign/run_edits.hpp"

namespace ff::campaign {
namespace {

constexpr std::uint64_t kLhsStream = 0x4C4853;  // "LHS": the strata's shuffle of parameter k
constexpr std::uint64_t kRunSeedStream = 1;     // the run's own noise seed

// Each parameter's shuffled strata (latin hypercube): perm[k][i] is run i's stratum of parameter k.
std::vector<std::vector<std::uint64_t>> strata(const CampaignSpec& c, std::uint64_t runs, std::uint64_t seed) {
  std::vector<std::vector<std::uint64_t>> perm(c.parameters.size());
  for (std::size_t k = 0; k < perm.size(); ++k) {
    std::vector<std::uint64_t>& p = perm[k];
    p.resize(runs);
    std::iota(p.begin(), p.end(), 0);
    Rng rng(derive_seed(seed, k, kLhsStream));
    for (std::uint64_t i = runs; i > 1; --i) std::swap(p[i - 1], p[rng.below(i)]);  // Fisher-Yates
  }
  return perm;
}

}  // namespace

std::string exact_number(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::vector<std::string> csv_cells(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

double normal_quantile(double p) {
  // Acklam's coefficients.
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
                             1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                             6.680131188771972e+01,  -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                             -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                             3.754408661907416e+00};
  constexpr double kLow = 0.02425;
  double x = 0.0;
  if (p < kLow) {
    const double q = std::sqrt(-2 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  } else if (p <= 1 - kLow) {
    const double q = p - 0.5, r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
  } else {
    const double q = std::sqrt(-2 * std::log(1 - p));
    x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  }
  // One Halley step: e = Φ(x) − p, u = e √(2π) exp(x²/2).
  const double e = normal_cdf(x) - p;
  const double u = e * std::sqrt(2 * 3.14159265358979323846) * std::exp(x * x / 2);
  return x - u / (1 + x * u / 2);
}

double value_at(const Parameter& p, double u) {
  switch (p.dist) {
    case Distribution::kUniform: return p.min + u * (p.max - p.min);
    case Distribution::kNormal: {
      if (!p.truncated()) return p.mean + p.sd * normal_quantile(u);
      const double lo = normal_cdf((p.min - p.mean) / p.sd), hi = normal_cdf((p.max - p.mean) / p.sd);
      return std::clamp(p.mean + p.sd * normal_quantile(lo + u * (hi - lo)), p.min, p.max);
    }
    case Distribution::kChoice: {
      const std::size_t k = p.labels.empty() ? p.values.size() : p.labels.size();
      return static_cast<double>(std::min(k - 1, static_cast<std::size_t>(u * static_cast<double>(k))));
    }
  }
  return 0.0;
}

bool plan_campaign(const CampaignSpec& c, std::uint64_t runs, std::uint64_t seed, std::vector<RunDraw>& out,
                   std::string& error) {
  out.clear();
  out.reserve(runs);
  const std::vector<std::vector<std::uint64_t>> perm = c.latin_hypercube ? strata(c, runs, seed)
                                                                         : std::vector<std::vector<std::uint64_t>>{};
  description::Scenario s;
  for (std::uint64_t i = 0; i < runs; ++i) {
    RunDraw d;
    d.index = i;
    d.seed = derive_seed(seed, i, kRunSeedStream);
    Rng rng(derive_seed(seed, i));
    for (std::size_t k = 0; k < c.parameters.size(); ++k) {
      double u = rng.uniform();
      if (c.latin_hypercube) u = (static_cast<double>(perm[k][i]) + u) / static_cast<double>(runs);
      d.values.push_back(value_at(c.parameters[k], u));
    }
    if (!build_run(c, d, s, error)) return false;
    out.push_back(std::move(d));
  }
  return true;
}

const FaultKind* fault_kind_of(const CampaignSpec& c, const RunDraw& d) {
  for (std::size_t k = 0; k < c.parameters.size(); ++k) {
    const Parameter& p = c.parameters[k];
    if (p.target != Target::kFaultKind) continue;
    const std::string& name = p.labels[static_cast<std::size_t>(d.values[k])];
    for (const FaultKind& f : c.fault_kinds)
      if (f.name == name) return &f;
  }
  return nullptr;
}

bool build_run(const CampaignSpec& c, const RunDraw& d, description::Scenario& out, std::string& error) {
  out = c.base;
  RunEdits edits(c, d, out);
  for (std::size_t k = 0; k < c.parameters.size(); ++k) {
    std::string problem;
    if (!edits.apply(c.parameters[k], d.values[k], problem)) {
      error = c.file + ": run " + std::to_string(d.index) + ": parameters." + c.parameters[k].name + " = " +
              exact_number(d.values[k]) + ": " + problem;
      return false;
    }
  }
  std::string problem;
  if (!edits.finish(problem)) {
    error = c.file + ": run " + std::to_string(d.index) + ": " + problem;
    return false;
  }
  return true;
}

std::string runs_csv_header(const CampaignSpec& c) {
  std::string h = "index,seed";
  for (const Parameter& p : c.parameters) h += "," + p.name;
  return h;
}

std::string runs_csv_row(const CampaignSpec& c, const RunDraw& d) {
  std::string row = std::to_string(d.index) + "," + std::to_string(d.seed);
  for (std::size_t k = 0; k < c.parameters.size(); ++k) {
    const Parameter& p = c.parameters[k];
    const double v = d.values[k];
    if (p.dist != Distribution::kChoice) row += "," + exact_number(v);
    else if (!p.labels.empty()) row += "," + p.labels[static_cast<std::size_t>(v)];
    else row += "," + exact_number(p.values[static_cast<std::size_t>(v)]);
  }
  return row;
}

bool write_runs_csv(const std::string& path, const CampaignSpec& c, const std::vector<RunDraw>& draws,
                    std::string& error) {
  std::ofstream f(path);
  f << runs_csv_header(c) << '\n';
  for (const RunDraw& d : draws) f << runs_csv_row(c, d) << '\n';
  f.close();
  if (!f) error = path + ": cannot write it";
  return static_cast<bool>(f);
}

namespace {

// One cell of runs.csv back into a draw's value; false if it is not one.
bool parse_cell(const Parameter& p, const std::string& cell, double& v) {
  if (!p.labels.empty()) {
    const auto it = std::find(p.labels.begin(), p.labels.end(), cell);
    v = static_cast<double>(it - p.labels.begin());
    return it != p.labels.end();
  }
  char* end = nullptr;
  v = std::strtod(cell.c_str(), &end);
  if (cell.empty() || *end != '\0' || !std::isfinite(v)) return false;
  if (p.dist != Distribution::kChoice) return true;
  const auto it = std::find(p.values.begin(), p.values.end(), v);
  v = static_cast<double>(it - p.values.begin());
  return it != p.values.end();
}

}  // namespace

bool read_runs_csv(const std::string& path, const CampaignSpec& c, std::vector<RunDraw>& out, std::string& error) {
  std::ifstream f(path);
  std::string line;
  if (!f || !std::getline(f, line)) {
    error = path + ": cannot read it (plan the campaign first: freefloat campaign plan)";
    return false;
  }
  if (line != runs_csv_header(c)) {
    error = path + ": its columns are not the campaign's parameters (" + c.file + " changed since it was planned?)";
    return false;
  }
  out.clear();
  for (std::size_t row = 2; std::getline(f, line); ++row) {
    const std::vector<std::string> cells = csv_cells(line);
    RunDraw d;
    bool ok = cells.size() == c.parameters.size() + 2;
    if (ok) {
      d.index = std::strtoull(cells[0].c_str(), nullptr, 10);
      d.seed = std::strtoull(cells[1].c_str(), nullptr, 10);
      ok = d.index == out.size();
    }
    for (std::size_t k = 0; ok && k < c.parameters.size(); ++k) {
      double v = 0.0;
      ok = parse_cell(c.parameters[k], cells[k + 2], v);
      d.values.push_back(v);
    }
    if (!ok) {
      error = path + ": line " + std::to_string(row) + ": not a run of this campaign";
      return false;
    }
    out.push_back(std::move(d));
  }
  return true;
}

}  // namespace ff::campaign
