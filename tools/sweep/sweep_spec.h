// Sweep files for `selene sweep`: a scenario, a number of runs, a base seed,
// distributions over scenario keys and the report.json figures to aggregate
// (LSOS §III: many runs with parametric variations give a statistical
// measure of the mission rather than one deterministic result).
//
//   scenario: ../south_pole_power.yaml     # relative to the sweep file
//   runs: 100
//   seed: 2026
//   set: {time.duration_s: 3600}           # the same for every run
//   backend: {kind: local, workers: 2}     # or {kind: slurm, partition: debug, time_limit: "00:10:00"}
//   parameters:
//     power.consumer.mass_kg: {distribution: uniform, low: 2700, high: 3300}
//     power.consumer.hotel_load_w: {distribution: normal, mean: 300, sd: 30, low: 200}
//     power.consumer.rolling_resistance_fraction: {distribution: lognormal, median: 0.05, sigma: 0.2}
//     soil.class: {distribution: choice, values: [lunar_classic, grc1]}
//   figures: [energy_consumed_Wh, battery_soc_final, hazards.tip_margin_min_deg]
//
// Draws are a pure function of (base seed, run index, parameter key): a
// Slurm array task and the local pool draw the same values, and adding a
// parameter leaves the draws of the others unchanged. Each run's own `seed`
// is derived the same way. Every error names the sweep file (line and
// column where there is one), the parameter and what is wrong.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "selene/runtime/config.h"

namespace selene::sweep {

struct Distribution {
  enum class Kind { kUniform, kNormal, kLognormal, kChoice };
  Kind kind = Kind::kUniform;
  // uniform: low, high (low < high); normal: mean, sd (sd > 0);
  // lognormal: mu, sigma of ln X (sigma > 0; `median: m` gives mu = ln m)
  double a = 0, b = 0;
  // truncation of normal and lognormal, inclusive; for uniform, a and b
  std::optional<double> low, high;
  std::vector<std::string> values;  // choice, as scenario values
  std::vector<double> weights;      // choice; empty: equal
};

// One drawn value: the text given to `selene run --set`, and the number
// where the key is numeric (for correlations).
struct Draw {
  std::string text;
  std::optional<double> number;
};

struct SweepParameter {
  std::string key;  // a scenario key
  FieldType type = FieldType::kDouble;
  Distribution dist;
  std::string where;  // "FILE:LINE:COL" of the parameter, for messages
};

struct SweepBackend {
  enum class Kind { kLocal, kSlurm };
  Kind kind = Kind::kLocal;
  int workers = 0;  // local: at most this many runs at a time; 0: the cores this process may use
  // slurm
  std::string partition;                // empty: the cluster's default
  std::string time_limit;               // sbatch --time per array task; empty: the partition's
  int max_parallel = 0;                 // array throttle (--array=0-N%M); 0: none
  std::vector<std::string> sbatch_args; // passed to sbatch as they are
};

struct SweepSpec {
  std::filesystem::path file;      // the sweep file, absolute
  std::string name;                // for the summary; default: the file's stem
  std::filesystem::path scenario;  // absolute
  int64_t runs = 0;
  uint64_t seed = 0;
  std::vector<std::string> fixed;  // "key=value" for every run, in file order
  std::vector<SweepParameter> parameters;
  std::vector<std::string> figures;  // dotted JSON paths into report.json
  SweepBackend backend;
  // keep each run's plots and series.csv (OUT/runs/NNNN/*.png); off, a run
  // writes its report.json and log only (report.plots=false)
  bool keep_run_plots = false;
};

// Reads and checks a sweep file against the scenario schema: unknown keys
// and parameters, bad distributions (low >= high, sd <= 0, ...), a
// distribution reaching outside its key's range, choice values the key
// does not take. Throws selene::Error.
SweepSpec LoadSweep(const std::filesystem::path& file, const Schema& schema);
// Same, from text; `file` stands for the file in messages and anchors the
// scenario's relative path.
SweepSpec LoadSweepFromString(const std::string& yaml, const std::filesystem::path& file, const Schema& schema);

// Checks one distribution's own parameters; `what` names it in messages.
void ValidateDistribution(const Distribution& d, const std::string& what);

// A value of `d` for run `run` of a sweep seeded `seed`, on the stream of
// `key`. Deterministic; throws selene::Error only when a truncated
// distribution cannot be sampled.
double DrawNumber(const Distribution& d, uint64_t seed, int64_t run, const std::string& key);
Draw DrawParameter(const SweepParameter& p, uint64_t seed, int64_t run);
// The `seed` key of run `run` (0 <= seed <= INT64_MAX).
int64_t RunSeed(uint64_t seed, int64_t run);
// The fixed keys, the drawn ones and the seed of a run, as --set overrides.
std::vector<std::string> RunOverrides(const SweepSpec& spec, int64_t run);

// Draws every run and checks it: each drawn value inside its key's range,
// and the run's whole scenario loads. Throws selene::Error naming the sweep
// file, the run and the parameter.
void CheckRuns(const SweepSpec& spec, const Schema& schema);

// "uniform(2700, 3300)", for tables.
std::string DescribeDistribution(const Distribution& d);

}  // namespace selene::sweep
