// `selene sweep`: the distributions, the statistics, the sweep file's
// checks, and sweeps run through the command line on the local pool.
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "session/scenario_schema.h"
#include "sweep/sweep_command.h"
#include "sweep/sweep_spec.h"
#include "sweep/sweep_stats.h"
#include "selene/runtime/check.h"
#include "../tools/cli_support.h"
#include "support.h"

namespace {

namespace fs = std::filesystem;
using selene::Error;
using selene::sweep::Distribution;

// ------------------------------------------------------------ statistics

TEST(SweepStats, PercentilesMeanAndSdMatchAHandComputedExample) {
  // sorted 1 2 3 4 10; type-7 quantiles: h = 4q
  //   p5: h = 0.2 -> 1 + 0.2 (2 - 1) = 1.2;  p50: h = 2 -> 3;  p95: h = 3.8 -> 4 + 0.8 (10 - 4) = 8.8
  //   mean 4; squared deviations 9 4 1 0 36 = 50; sd = sqrt(50 / 4)
  const selene::sweep::Summary s = selene::sweep::Summarize({4, 1, 10, 3, 2});
  EXPECT_EQ(s.n, 5);
  EXPECT_DOUBLE_EQ(s.mean, 4.0);
  EXPECT_DOUBLE_EQ(s.sd, std::sqrt(12.5));
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(s.max, 10.0);
  EXPECT_NEAR(s.p5, 1.2, 1e-12);
  EXPECT_DOUBLE_EQ(s.p50, 3.0);
  EXPECT_NEAR(s.p95, 8.8, 1e-12);
  // an even count: the median halfway between the middle two
  EXPECT_DOUBLE_EQ(selene::sweep::Quantile({1, 2, 3, 4}, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(selene::sweep::Quantile({1, 2, 3, 4}, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(selene::sweep::Quantile({1, 2, 3, 4}, 1.0), 4.0);
  // one value: no spread
  const selene::sweep::Summary one = selene::sweep::Summarize({7});
  EXPECT_EQ(one.n, 1);
  EXPECT_DOUBLE_EQ(one.sd, 0.0);
  EXPECT_DOUBLE_EQ(one.p5, 7.0);
  EXPECT_DOUBLE_EQ(one.p95, 7.0);
  EXPECT_EQ(selene::sweep::Summarize({}).n, 0);
  // equal values: exactly that value, no spread from rounding
  const selene::sweep::Summary same = selene::sweep::Summarize(std::vector<double>(100, 75.64613889976427));
  EXPECT_EQ(same.mean, 75.64613889976427);
  EXPECT_EQ(same.sd, 0.0);
}

TEST(SweepStats, CorrelationOfHandExamples) {
  using selene::sweep::Correlation;
  // x 1 2 3, y 1 3 2: sxy = 1, sxx = 2, syy = 2 -> r = 0.5
  EXPECT_NEAR(*Correlation({1, 2, 3}, {1, 3, 2}), 0.5, 1e-12);
  EXPECT_NEAR(*Correlation({1, 2, 3, 4}, {3, 5, 7, 9}), 1.0, 1e-12);
  EXPECT_NEAR(*Correlation({1, 2, 3, 4}, {4, 3, 2, 1}), -1.0, 1e-12);
  EXPECT_FALSE(Correlation({1, 2, 3}, {5, 5, 5}).has_value());
  EXPECT_FALSE(Correlation({1, 2}, {1, 2}).has_value());
}

// ------------------------------------------------------------ distributions

Distribution Uniform(double low, double high) {
  Distribution d;
  d.kind = Distribution::Kind::kUniform;
  d.a = low;
  d.b = high;
  return d;
}

Distribution Normal(double mean, double sd) {
  Distribution d;
  d.kind = Distribution::Kind::kNormal;
  d.a = mean;
  d.b = sd;
  return d;
}

std::vector<double> Draws(const Distribution& d, int n, uint64_t seed = 11, const std::string& key = "k") {
  std::vector<double> v;
  for (int run = 0; run < n; ++run) v.push_back(selene::sweep::DrawNumber(d, seed, run, key));
  return v;
}

TEST(SweepDistributions, DrawsAreAFunctionOfSeedRunAndKey) {
  const Distribution d = Normal(10, 2);
  const double a = selene::sweep::DrawNumber(d, 42, 7, "power.consumer.mass_kg");
  EXPECT_EQ(a, selene::sweep::DrawNumber(d, 42, 7, "power.consumer.mass_kg"));
  EXPECT_NE(a, selene::sweep::DrawNumber(d, 42, 8, "power.consumer.mass_kg"));
  EXPECT_NE(a, selene::sweep::DrawNumber(d, 43, 7, "power.consumer.mass_kg"));
  EXPECT_NE(a, selene::sweep::DrawNumber(d, 42, 7, "power.consumer.hotel_load_w"));
  EXPECT_EQ(selene::sweep::RunSeed(42, 7), selene::sweep::RunSeed(42, 7));
  EXPECT_NE(selene::sweep::RunSeed(42, 7), selene::sweep::RunSeed(42, 8));
  EXPECT_GE(selene::sweep::RunSeed(42, 7), 0);
}

TEST(SweepDistributions, UniformStaysInsideAndHasItsMean) {
  constexpr int kN = 20000;
  const auto v = Draws(Uniform(2, 5), kN);
  double sum = 0;
  for (const double x : v) {
    ASSERT_GE(x, 2.0);
    ASSERT_LT(x, 5.0);
    sum += x;
  }
  // the mean of n uniforms: 3.5 with sd (b - a) / sqrt(12 n); 5 sd
  EXPECT_NEAR(sum / kN, 3.5, 5 * 3 / std::sqrt(12.0 * kN));
  const selene::sweep::Summary s = selene::sweep::Summarize(v);
  EXPECT_NEAR(s.p50, 3.5, 0.05);
  EXPECT_NEAR(s.sd, 3 / std::sqrt(12.0), 0.02);
}

TEST(SweepDistributions, NormalAndTruncatedNormalAgainstClosedForms) {
  constexpr int kN = 20000;
  const selene::sweep::Summary s = selene::sweep::Summarize(Draws(Normal(300, 30), kN));
  EXPECT_NEAR(s.mean, 300, 5 * 30 / std::sqrt(kN));
  EXPECT_NEAR(s.sd, 30, 0.6);
  // p95 of a normal: mean + 1.6449 sd
  EXPECT_NEAR(s.p95, 300 + 1.6449 * 30, 1.5);
  // truncated below at the mean: a half-normal, mean mu + sd sqrt(2 / pi)
  Distribution half = Normal(300, 30);
  half.low = 300;
  const auto v = Draws(half, kN);
  for (const double x : v) ASSERT_GE(x, 300.0);
  const selene::sweep::Summary h = selene::sweep::Summarize(v);
  EXPECT_NEAR(h.mean, 300 + 30 * std::sqrt(2 / std::numbers::pi), 1.0);
  // truncated on both sides: inside the bounds
  Distribution both = Normal(0, 1);
  both.low = -0.5;
  both.high = 2.0;
  for (const double x : Draws(both, 2000)) {
    ASSERT_GE(x, -0.5);
    ASSERT_LE(x, 2.0);
  }
}

TEST(SweepDistributions, LognormalHasItsMedianAndMean) {
  constexpr int kN = 20000;
  Distribution d;
  d.kind = Distribution::Kind::kLognormal;
  d.a = std::log(0.05);
  d.b = 0.25;
  const selene::sweep::Summary s = selene::sweep::Summarize(Draws(d, kN));
  EXPECT_GT(s.min, 0.0);
  EXPECT_NEAR(s.p50, 0.05, 0.05 * 0.02);
  EXPECT_NEAR(s.mean, 0.05 * std::exp(0.25 * 0.25 / 2), 0.05 * 0.01);
}

TEST(SweepDistributions, ChoiceFollowsItsWeights) {
  Distribution d;
  d.kind = Distribution::Kind::kChoice;
  d.values = {"a", "b", "c"};
  d.weights = {1, 0, 3};
  int count[3] = {0, 0, 0};
  constexpr int kN = 8000;
  for (const double x : Draws(d, kN)) ++count[static_cast<int>(x)];
  EXPECT_EQ(count[1], 0);
  // binomial p = 0.25: sd sqrt(n p (1 - p)) ~ 39; 5 sd
  EXPECT_NEAR(count[0], kN / 4, 200);
  EXPECT_EQ(count[0] + count[2], kN);
}

TEST(SweepDistributions, InvalidBoundsAreClearErrors) {
  const auto message = [](const Distribution& d) {
    try {
      selene::sweep::ValidateDistribution(d, "parameter 'x'");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message(Uniform(3, 3)), "parameter 'x': uniform needs low < high, got low 3 and high 3");
  EXPECT_EQ(message(Uniform(4, 1)), "parameter 'x': uniform needs low < high, got low 4 and high 1");
  EXPECT_EQ(message(Normal(1, 0)), "parameter 'x': normal needs sd > 0, got 0");
  EXPECT_EQ(message(Normal(1, -2)), "parameter 'x': normal needs sd > 0, got -2");
  Distribution t = Normal(0, 1);
  t.low = 2;
  t.high = 1;
  EXPECT_EQ(message(t), "parameter 'x': normal truncation needs low < high, got low 2 and high 1");
  t.low = 5;  // keeps 3e-7 of the mass
  t.high = std::nullopt;
  EXPECT_NE(message(t).find("keeps only"), std::string::npos) << message(t);
  Distribution ln;
  ln.kind = Distribution::Kind::kLognormal;
  ln.a = 0;
  ln.b = 0.5;
  ln.low = 0;
  EXPECT_NE(message(ln).find("truncation low 0 must be > 0"), std::string::npos) << message(ln);
  Distribution c;
  c.kind = Distribution::Kind::kChoice;
  c.values = {"a", "b"};
  c.weights = {1};
  EXPECT_EQ(message(c), "parameter 'x': choice has 2 values but 1 weights");
  EXPECT_EQ(message(Uniform(0, 1)), "no error");
}

// ------------------------------------------------------------ sweep files

const fs::path kScenarios = fs::path(selene_test::SourceDir()) / "tools/scenarios";
const fs::path kSweepFile = kScenarios / "sweeps/test.yaml";  // stands for the file in messages

std::string Sweep(const std::string& parameters, const std::string& extra = "") {
  return "scenario: ../south_pole_power.yaml\nruns: 20\nseed: 5\nset: {time.duration_s: 30}\n" + extra +
         "parameters:\n" + parameters + "figures: [energy_consumed_Wh, hazards.tip_margin_min_deg]\n";
}

std::string LoadError(const std::string& yaml) {
  try {
    const auto spec = selene::sweep::LoadSweepFromString(yaml, kSweepFile, selene::session::ScenarioSchema());
    selene::sweep::CheckRuns(spec, selene::session::ScenarioSchema());
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

TEST(SweepFile, ReadsScenarioParametersFiguresAndBackend) {
  const auto spec = selene::sweep::LoadSweepFromString(
      Sweep("  power.consumer.mass_kg: {distribution: uniform, low: 2800, high: 3200}\n"
            "  rover.contact: {distribution: choice, values: [soil, rigid], weights: [3, 1]}\n"
            "  loop.rt_priority: {distribution: uniform, low: 0, high: 10}\n",
            "backend: {kind: slurm, partition: debug, time_limit: '00:05:00', max_parallel: 2}\n"),
      kSweepFile, selene::session::ScenarioSchema());
  EXPECT_EQ(spec.scenario, (kScenarios / "south_pole_power.yaml").lexically_normal());
  EXPECT_EQ(spec.runs, 20);
  EXPECT_EQ(spec.seed, 5u);
  EXPECT_EQ(spec.fixed, std::vector<std::string>{"time.duration_s=30"});
  ASSERT_EQ(spec.parameters.size(), 3u);
  EXPECT_EQ(spec.parameters[1].dist.values, (std::vector<std::string>{"soil", "rigid"}));
  EXPECT_EQ(spec.figures, (std::vector<std::string>{"energy_consumed_Wh", "hazards.tip_margin_min_deg"}));
  EXPECT_EQ(spec.backend.kind, selene::sweep::SweepBackend::Kind::kSlurm);
  EXPECT_EQ(spec.backend.partition, "debug");
  EXPECT_EQ(spec.backend.max_parallel, 2);
  EXPECT_NO_THROW(selene::sweep::CheckRuns(spec, selene::session::ScenarioSchema()));
  // a run's overrides: plots off (no keep_run_plots), the fixed keys, the
  // draws (an integer key rounded), the seed
  const auto o = selene::sweep::RunOverrides(spec, 3);
  ASSERT_EQ(o.size(), 6u);
  EXPECT_EQ(o[0], "report.plots=false");
  EXPECT_EQ(o[1], "time.duration_s=30");
  EXPECT_EQ(o[2].rfind("power.consumer.mass_kg=", 0), 0u);
  const double mass = std::stod(o[2].substr(o[2].find('=') + 1));
  EXPECT_GE(mass, 2800);
  EXPECT_LT(mass, 3200);
  EXPECT_TRUE(o[3] == "rover.contact=soil" || o[3] == "rover.contact=rigid") << o[3];
  EXPECT_EQ(o[4].find('.', o[4].find('=')), std::string::npos) << o[4];
  EXPECT_EQ(o[5], "seed=" + std::to_string(selene::sweep::RunSeed(5, 3)));
  // the batch script of the array: one task per run, throttled
  const std::string script = selene::sweep::SlurmBatchScript(spec, "/opt/selene", "/data/out");
  EXPECT_NE(script.find("#SBATCH --array=0-19%2\n"), std::string::npos) << script;
  EXPECT_NE(script.find("#SBATCH --partition=debug\n"), std::string::npos) << script;
  EXPECT_NE(script.find("#SBATCH --time=00:05:00\n"), std::string::npos) << script;
  EXPECT_NE(script.find("exec '/opt/selene' sweep '" + kSweepFile.string() +
                        "' --out '/data/out' --task \"$SLURM_ARRAY_TASK_ID\"\n"),
            std::string::npos)
      << script;
}

TEST(SweepFile, UnknownParameterNamesFileLineAndSuggests) {
  EXPECT_EQ(LoadError(Sweep("  power.consumer.mass_kgg: {distribution: uniform, low: 1, high: 2}\n")),
            kSweepFile.string() +
                ":6:3: parameter 'power.consumer.mass_kgg' is not a scenario key; did you mean "
                "'power.consumer.mass_kg'? (selene scenario schema lists them)");
  EXPECT_NE(LoadError(Sweep("  power.consumer: {distribution: uniform, low: 1, high: 2}\n"))
                .find("parameter 'power.consumer' is a section"),
            std::string::npos);
  EXPECT_NE(LoadError(Sweep("  seed: {distribution: uniform, low: 1, high: 2}\n")).find("parameter 'seed'"),
            std::string::npos);
  EXPECT_NE(LoadError("scenario: ../south_pole_power.yaml\nrunz: 3\n").find("unknown key 'runz'"), std::string::npos);
  EXPECT_NE(LoadError("scenario: ../south_pole_power.yaml\nruns: 2\nseed: 1\nset: {time.duraton_s: 5}\n"
                      "parameters: {power.consumer.mass_kg: {distribution: uniform, low: 2900, high: 3100}}\n"
                      "figures: [distance_m]\n")
                .find("set: 'time.duraton_s' is not a scenario key; did you mean 'time.duration_s'?"),
            std::string::npos);
}

TEST(SweepFile, InvalidDistributionsNameFileParameterAndWhatIsWrong) {
  EXPECT_EQ(LoadError(Sweep("  power.consumer.mass_kg: {distribution: uniform, low: 3200, high: 2800}\n")),
            kSweepFile.string() +
                ":6:27: parameter 'power.consumer.mass_kg': uniform needs low < high, got low 3200 and high 2800");
  EXPECT_EQ(LoadError(Sweep("  power.consumer.hotel_load_w: {distribution: normal, mean: 300, sd: 0}\n")),
            kSweepFile.string() + ":6:32: parameter 'power.consumer.hotel_load_w': normal needs sd > 0, got 0");
  EXPECT_NE(LoadError(Sweep("  power.consumer.hotel_load_w: {distribution: gaussian, mean: 300, sd: 3}\n"))
                .find("unknown distribution 'gaussian' (expected uniform, normal, lognormal, choice)"),
            std::string::npos);
  EXPECT_NE(LoadError(Sweep("  power.consumer.hotel_load_w: {distribution: normal, mean: 300}\n"))
                .find("normal distribution needs 'sd'"),
            std::string::npos);
  EXPECT_NE(LoadError(Sweep("  power.consumer.hotel_load_w: {distribution: uniform, low: 1, hi: 2}\n"))
                .find("unknown key 'hi'"),
            std::string::npos);
  // a numeric distribution on a choice key; a choice value the key does not take
  EXPECT_NE(LoadError(Sweep("  rover.contact: {distribution: uniform, low: 0, high: 1}\n"))
                .find("parameter 'rover.contact' takes a choice value; only 'choice' draws it"),
            std::string::npos);
  const std::string bad_value = LoadError(Sweep("  rover.contact: {distribution: choice, values: [soil, rigd]}\n"));
  EXPECT_NE(bad_value.find(kSweepFile.string() + ":6:3: parameter 'rover.contact': choice value 'rigd' is not valid"),
            std::string::npos)
      << bad_value;
  EXPECT_NE(bad_value.find("did you mean 'rigid'?"), std::string::npos) << bad_value;
}

TEST(SweepFile, DrawsOutsideTheKeysRangeAreErrors) {
  // uniform bounds past the key's range [0, 1]: refused as written
  EXPECT_EQ(LoadError(Sweep("  power.battery.initial_soc: {distribution: uniform, low: 0.5, high: 1.2}\n")),
            kSweepFile.string() +
                ":6:3: parameter 'power.battery.initial_soc': uniform(0.5, 1.2) reaches outside the key's range 0 .. "
                "1 (selene scenario schema)");
  // an untruncated normal: refused at the first run that draws outside
  const std::string e = LoadError(Sweep("  power.battery.initial_soc: {distribution: normal, mean: 0.9, sd: 0.2}\n"));
  EXPECT_EQ(e.rfind(kSweepFile.string() + ":6:3: parameter 'power.battery.initial_soc': run ", 0), 0u) << e;
  EXPECT_NE(e.find("outside the key's range 0 .. 1; truncate the distribution"), std::string::npos) << e;
  // truncated inside the range: fine
  EXPECT_EQ(LoadError(Sweep("  power.battery.initial_soc: {distribution: normal, mean: 0.9, sd: 0.2, high: 1}\n")),
            "no error");
}

TEST(SweepFile, EveryShippedSweepIsValid) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(kScenarios / "sweeps")) {
    if (e.path().extension() != ".yaml") continue;
    ++n;
    try {
      const auto spec = selene::sweep::LoadSweep(e.path(), selene::session::ScenarioSchema());
      selene::sweep::CheckRuns(spec, selene::session::ScenarioSchema());
    } catch (const Error& x) {
      ADD_FAILURE() << x.what();
    }
  }
  EXPECT_GE(n, 1);
}

// ------------------------------------------------------------ the command line

using selene_test::ReadJson;
using selene_test::Result;
using selene_test::Selene;
using selene_test::TempDir;

// A short sweep file of the south-pole power traverse, written into dir.
fs::path WriteSweep(const fs::path& dir, int runs, const std::string& parameters) {
  const fs::path f = dir / "sweep.yaml";
  std::ofstream(f) << "scenario: " << (kScenarios / "south_pole_power.yaml").string() << "\n"
                   << "runs: " << runs << "\nseed: 99\n"
                   << "set: {time.duration_s: 120, log.level: warn}\n"
                   << "backend: {kind: local, workers: 2}\n"
                   << "parameters:\n"
                   << parameters
                   << "figures: [energy_consumed_Wh, battery_soc_final, distance_m, no_such.figure]\n";
  return f;
}

TEST(SweepCli, LocalPoolRunsRecordsAndAggregates) {
  const fs::path dir = TempDir("pool");
  const fs::path file = WriteSweep(dir, 5,
                                   "  power.consumer.hotel_load_w: {distribution: uniform, low: 200, high: 600}\n"
                                   "  power.battery.initial_soc: {distribution: normal, mean: 0.7, sd: 0.05, low: 0.5, high: 0.9}\n");
  const Result r = Selene("sweep " + file.string() + " --out " + (dir / "out").string());
  ASSERT_EQ(r.code, 0) << r.output;
  const nlohmann::json agg = ReadJson(dir / "out/sweep.json");
  EXPECT_EQ(agg["runs_ok"], 5);
  EXPECT_EQ(agg["runs_failed"], 0);
  EXPECT_EQ(agg["backend"]["kind"], "local");
  // every run's report, read here on its own: the figures and the statistics agree
  std::vector<double> energy;
  for (int run = 0; run < 5; ++run) {
    const fs::path rd = dir / "out/runs" / fmt::format("{:04d}", run);
    const nlohmann::json rec = ReadJson(rd / "run.json");
    const nlohmann::json rep = ReadJson(rd / "report.json");
    EXPECT_TRUE(rec["ok"].get<bool>());
    EXPECT_EQ(rep["seed"], rec["seed"]);
    EXPECT_DOUBLE_EQ(rep["sim_time_s"].get<double>(), 120.0);
    energy.push_back(rep["energy_consumed_Wh"].get<double>());
    EXPECT_DOUBLE_EQ(agg["runs"][run]["figures"]["energy_consumed_Wh"].get<double>(), energy.back());
    // the hotel load alone over 120 s is the floor of the energy used
    EXPECT_GE(energy.back(), rec["parameters"]["power.consumer.hotel_load_w"].get<double>() * 120 / 3600 - 1e-9);
  }
  double mean = 0;
  for (const double e : energy) mean += e / 5;
  std::sort(energy.begin(), energy.end());
  const auto& st = agg["statistics"]["energy_consumed_Wh"];
  EXPECT_EQ(st["n"], 5);
  EXPECT_NEAR(st["mean"].get<double>(), mean, 1e-9 * mean);
  EXPECT_DOUBLE_EQ(st["p50"].get<double>(), energy[2]);
  EXPECT_DOUBLE_EQ(st["min"].get<double>(), energy[0]);
  // the energy grows with the hotel load (the rest is the same traverse)
  EXPECT_GT(agg["correlation"]["energy_consumed_Wh"]["power.consumer.hotel_load_w"].get<double>(), 0.95);
  // a figure no report has is counted as missing, not invented
  EXPECT_EQ(agg["statistics"]["no_such.figure"]["n"], 0);
  EXPECT_EQ(agg["statistics"]["no_such.figure"]["missing"], 5);
  for (const char* f : {"summary.md", "summary.csv", "hist_energy_consumed_Wh.png", "tornado_energy_consumed_Wh.png",
                        "scatter_energy_consumed_Wh.png"})
    EXPECT_TRUE(fs::exists(dir / "out" / f)) << f;
  // no chart for a figure no run reported
  EXPECT_FALSE(fs::exists(dir / "out/hist_no_such_figure.png"));
  EXPECT_FALSE(fs::exists(dir / "out/tornado_no_such_figure.png"));
  // the runs keep their reports, not their plots (keep_run_plots: true keeps them)
  EXPECT_TRUE(fs::exists(dir / "out/runs/0000/report.json"));
  EXPECT_FALSE(fs::exists(dir / "out/runs/0000/energy.png"));
  EXPECT_FALSE(fs::exists(dir / "out/runs/0000/series.csv"));
  const std::string table = selene_test::Slurp(dir / "out/summary.md");
  EXPECT_NE(table.find("| figure | mean | sd | p5 | p50 | p95 | n ok / failed |"), std::string::npos) << table;
  EXPECT_NE(table.find("| energy_consumed_Wh | "), std::string::npos) << table;
  EXPECT_NE(table.find("| 5 / 0 |"), std::string::npos) << table;

  // one run alone, as a Slurm array task runs it: the same draws and figures
  const Result t = Selene("sweep " + file.string() + " --out " + (dir / "task").string() + " --task 3");
  ASSERT_EQ(t.code, 0) << t.output;
  const nlohmann::json a = ReadJson(dir / "out/runs/0003/run.json");
  const nlohmann::json b = ReadJson(dir / "task/runs/0003/run.json");
  EXPECT_EQ(a["parameters"], b["parameters"]);
  EXPECT_EQ(a["seed"], b["seed"]);
  EXPECT_EQ(ReadJson(dir / "out/runs/0003/report.json")["energy_consumed_Wh"],
            ReadJson(dir / "task/runs/0003/report.json")["energy_consumed_Wh"]);
}

TEST(SweepCli, AFailedRunIsRecordedAndCountedNotFatal) {
  // runs drawing the second epoch leave the ephemeris range and fail at start
  const fs::path dir = TempDir("failed");
  const fs::path file = WriteSweep(dir, 6,
                                   "  time.epoch_utc: {distribution: choice, values: [2021-03-21T18:08:00Z, "
                                   "2100-12-31T23:59:00Z]}\n");
  const Result r = Selene("sweep " + file.string() + " --out " + (dir / "out").string());
  ASSERT_EQ(r.code, 3) << r.output;
  const nlohmann::json agg = ReadJson(dir / "out/sweep.json");
  int late = 0;
  for (const auto& run : agg["runs"]) {
    const bool is_late = run["parameters"]["time.epoch_utc"] == "2100-12-31T23:59:00Z";
    late += is_late;
    EXPECT_EQ(run["ok"].get<bool>(), !is_late) << run.dump();
    if (is_late) {
      EXPECT_EQ(run["exit_code"], 1);
      EXPECT_NE(run["log_tail"].get<std::string>().find("leaves the ephemeris range"), std::string::npos);
    }
  }
  ASSERT_GT(late, 0) << "the draws gave no failing run; pick another seed";
  ASSERT_LT(late, 6) << "the draws gave no good run; pick another seed";
  EXPECT_EQ(agg["runs_failed"], late);
  EXPECT_EQ(agg["statistics"]["energy_consumed_Wh"]["n"], 6 - late);
  EXPECT_EQ(agg["statistics"]["energy_consumed_Wh"]["failed"], late);
  // by value of the choice: the good epoch has every figure, the late one none
  const auto& by = agg["by_value"]["time.epoch_utc"];
  EXPECT_EQ(by["2021-03-21T18:08:00Z"]["energy_consumed_Wh"]["n"], 6 - late);
  EXPECT_EQ(by["2100-12-31T23:59:00Z"]["energy_consumed_Wh"]["n"], 0);
  EXPECT_TRUE(by["2100-12-31T23:59:00Z"]["energy_consumed_Wh"]["mean"].is_null());
  EXPECT_NE(r.output.find("## Failed runs"), std::string::npos) << r.output;
}

TEST(SweepCli, BadInputIsOneClearError) {
  const fs::path dir = TempDir("bad");
  const fs::path file = WriteSweep(dir, 3, "  power.consumer.hotel_loadw: {distribution: uniform, low: 1, high: 2}\n");
  const Result unknown = Selene("sweep " + file.string() + " --out " + (dir / "out").string());
  EXPECT_EQ(unknown.code, 1);
  EXPECT_EQ(unknown.output, "selene: error: " + file.string() +
                                ":7:3: parameter 'power.consumer.hotel_loadw' is not a scenario key; did you mean "
                                "'power.consumer.hotel_load_w'? (selene scenario schema lists them)\n");
  EXPECT_FALSE(fs::exists(dir / "out/runs"));  // nothing ran
  const fs::path bounds = WriteSweep(dir, 3, "  power.consumer.hotel_load_w: {distribution: uniform, low: 5, high: 2}\n");
  const Result b = Selene("sweep " + bounds.string());
  EXPECT_EQ(b.code, 1);
  EXPECT_NE(b.output.find(bounds.string() + ":7:32: parameter 'power.consumer.hotel_load_w': uniform needs low < high"),
            std::string::npos)
      << b.output;
  const Result missing = Selene("sweep /no/such/sweep.yaml");
  EXPECT_EQ(missing.output, "selene: error: /no/such/sweep.yaml: sweep file not found\n");
  // the Slurm backend without Slurm's commands on PATH
  const fs::path good = WriteSweep(dir, 2, "  power.consumer.hotel_load_w: {distribution: uniform, low: 200, high: 300}\n");
  const Result slurm = selene_test::Run("env PATH=/nonexistent " + selene_test::SeleneBinary() + " sweep " +
                                        good.string() + " --backend slurm --out " + (dir / "s").string() + " 2>&1");
  EXPECT_EQ(slurm.code, 1) << slurm.output;
  EXPECT_NE(slurm.output.find("backend slurm: sbatch is not on PATH"), std::string::npos) << slurm.output;
}

}  // namespace
