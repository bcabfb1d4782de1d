// `selene sweep SWEEP.yaml [--out DIR]`: parametric Monte Carlo runs of a
// scenario (see sweep_spec.h for the file), on a local process pool or as a
// Slurm job array, aggregated into statistics, a table and plots.
//
//   DIR/runs/NNNN/{run.json, run.log, report.json, ...}  one per run
//   DIR/sweep.json     the sweep, every run's draws and figures, the statistics
//   DIR/summary.md     the table: figure, mean, sd, p5, p50, p95, n ok / failed
//   DIR/summary.csv    the same as CSV
//   DIR/hist_FIGURE.png, DIR/tornado_FIGURE.png  histograms, correlation with each parameter
//   DIR/scatter_FIGURE.png  the figure against the parameter it correlates with most
//   DIR/slurm/         the batch script, sbatch's output, each array task's output
//
// Each run is a child `selene run` (this binary), so that a run that fails
// or crashes is recorded (exit code, the tail of its log) and counted, not
// fatal to the sweep.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "sweep/sweep_spec.h"

namespace selene::sweep {

struct SweepOptions {
  std::filesystem::path sweep_file;
  std::filesystem::path out_dir = "sweep-out";
  std::optional<std::string> backend;  // --backend local|slurm: overrides the file's
  std::optional<int> workers;          // --workers: overrides the file's
  std::optional<int64_t> task;         // --task I: run I alone (a Slurm array task)
  bool aggregate_only = false;         // --aggregate: summarise DIR/runs as they are
  const std::atomic<bool>* stop = nullptr;  // SIGINT/SIGTERM: start no more runs
};

// Returns the exit code: 0 when every run succeeded, 3 when some failed (the
// aggregate is written either way). Throws selene::Error on bad input
// (before any run starts), a missing sbatch or a failed submission.
int SweepCommand(const SweepOptions& options);

// Reads DIR/runs/NNNN/run.json and report.json of every run and writes
// sweep.json, summary.md, summary.csv and the plots. A run without a
// record counts as failed. Returns sweep.json's content.
nlohmann::json AggregateSweep(const SweepSpec& spec, const std::filesystem::path& out_dir,
                              const nlohmann::json& backend, double wall_time_s);

// The summary table (Markdown) of an aggregate.
std::string SummaryTable(const nlohmann::json& aggregate);

// The batch script of a Slurm job array: task I runs
// `BINARY sweep SWEEP --out DIR --task I`.
std::string SlurmBatchScript(const SweepSpec& spec, const std::filesystem::path& binary,
                             const std::filesystem::path& out_dir);

}  // namespace selene::sweep
