#include "sweep/sweep_spec.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>

#include <fmt/format.h>

#include "selene/runtime/check.h"
#include "selene/runtime/runtime_params.h"
#include "selene/vehicle/mission_params.h"

namespace selene::sweep {
namespace {

// ------------------------------------------------------------ random streams

// SplitMix64 (Steele, Lea and Flood 2014): a 64-bit state advanced by the
// golden-ratio increment and a strong finaliser. Its finaliser alone mixes
// (seed, key, run) into the state of an independent stream per draw.
uint64_t Mix64(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

uint64_t Fnv1a(const std::string& s) {
  uint64_t h = 0xcbf29ce484222325ULL;
  for (const unsigned char c : s) h = (h ^ c) * 0x100000001b3ULL;
  return h;
}

class Stream {
 public:
  Stream(uint64_t seed, int64_t run, const std::string& key)
      : state_(Mix64(Mix64(Mix64(seed) ^ Fnv1a(key)) ^ static_cast<uint64_t>(run))) {}
  uint64_t Next() {
    state_ += 0x9e3779b97f4a7c15ULL;
    return Mix64(state_);
  }
  // uniform on [0, 1), 53 bits
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  // standard normal (Box-Muller, the cosine half)
  double Normal() {
    const double u1 = 1.0 - Uniform();  // (0, 1]
    const double u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2 * std::numbers::pi * u2);
  }

 private:
  uint64_t state_;
};

// P(Z <= z) for a standard normal
double Phi(double z) { return 0.5 * std::erfc(-z / std::numbers::sqrt2); }

// The probability a truncated normal (or lognormal, in log space) keeps.
double KeptMass(const Distribution& d) {
  const auto z = [&](std::optional<double> x, double inf) {
    if (!x) return inf;
    const double v = d.kind == Distribution::Kind::kLognormal ? std::log(*x) : *x;
    return (v - d.a) / d.b;
  };
  return Phi(z(d.high, INFINITY)) - Phi(z(d.low, -INFINITY));
}

constexpr double kMinKeptMass = 0.01;
constexpr int kMaxRejections = 100000;

// ------------------------------------------------------------ YAML helpers

std::string Where(const std::filesystem::path& file, const YAML::Node& n) {
  return fmt::format("{}:{}:{}", file.string(), n.Mark().line + 1, n.Mark().column + 1);
}

std::string Join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}

// Every key of `map` must be one of `allowed`.
void CheckKeys(const YAML::Node& map, const std::vector<std::string>& allowed, const std::filesystem::path& file,
               const std::string& what) {
  for (const auto& kv : map) {
    const YAML::Node k = kv.first;
    const std::string name = k.IsScalar() ? k.Scalar() : "?";
    if (std::find(allowed.begin(), allowed.end(), name) == allowed.end())
      throw Error(fmt::format("{}: {}: unknown key '{}' (expected {}){}", Where(file, k), what, name, Join(allowed),
                              DidYouMean(allowed, name)));
  }
}

double Number(const YAML::Node& n, const std::filesystem::path& file, const std::string& what) {
  if (!n.IsScalar()) throw Error(fmt::format("{}: {}: expected a number", Where(file, n), what));
  const std::string& t = n.Scalar();
  double v = 0;
  const auto [p, ec] = std::from_chars(t.data() + (t.size() > 1 && t[0] == '+' ? 1 : 0), t.data() + t.size(), v);
  if (ec != std::errc() || p != t.data() + t.size() || t.empty() || !std::isfinite(v))
    throw Error(fmt::format("{}: {}: expected a finite number, got '{}'", Where(file, n), what, t));
  return v;
}

int64_t Integer(const YAML::Node& n, const std::filesystem::path& file, const std::string& what, int64_t min,
                int64_t max) {
  if (!n.IsScalar()) throw Error(fmt::format("{}: {}: expected an integer", Where(file, n), what));
  const std::string& t = n.Scalar();
  int64_t v = 0;
  const auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (ec != std::errc() || p != t.data() + t.size() || t.empty())
    throw Error(fmt::format("{}: {}: expected an integer, got '{}'", Where(file, n), what, t));
  if (v < min || v > max)
    throw Error(fmt::format("{}: {}: {} is out of range: expected {} .. {}", Where(file, n), what, v, min, max));
  return v;
}

std::string Text(const YAML::Node& n, const std::filesystem::path& file, const std::string& what) {
  if (!n.IsScalar()) throw Error(fmt::format("{}: {}: expected a plain value", Where(file, n), what));
  return n.Scalar();
}

std::string RangeText(const Field& f) {
  const bool lo = std::isfinite(f.min), hi = std::isfinite(f.max);
  const std::string unit = f.unit.empty() ? "" : " " + f.unit;
  if (lo && hi) return fmt::format("{} .. {}{}", f.min, f.max, unit);
  if (lo) return fmt::format(">= {}{}", f.min, unit);
  if (hi) return fmt::format("<= {}{}", f.max, unit);
  return "any value";
}

bool IsNumeric(FieldType t) { return t == FieldType::kDouble || t == FieldType::kInt; }

// The text of a drawn number for --set: integers rounded, doubles in their
// shortest exact form (the run gets exactly the drawn value).
Draw NumberDraw(double v, FieldType t) {
  if (t == FieldType::kInt) {
    const double r = std::round(v);
    return {fmt::format("{}", static_cast<int64_t>(r)), r};
  }
  return {fmt::format("{}", v), v};
}

Distribution ParseDistribution(const YAML::Node& node, const SweepParameter& p, const std::filesystem::path& file) {
  const std::string what = fmt::format("parameter '{}'", p.key);
  if (!node.IsMap())
    throw Error(fmt::format("{}: {}: expected a map such as {{distribution: uniform, low: 1, high: 2}}",
                            Where(file, node), what));
  const YAML::Node kind = node["distribution"];
  if (!kind) throw Error(fmt::format("{}: {}: no 'distribution' (uniform, normal, lognormal or choice)",
                                     Where(file, node), what));
  const std::string k = Text(kind, file, what + " distribution");
  Distribution d;
  const auto num = [&](const char* name, bool required) -> std::optional<double> {
    const YAML::Node n = node[name];
    if (!n) {
      if (required)
        throw Error(fmt::format("{}: {}: {} distribution needs '{}'", Where(file, node), what, k, name));
      return std::nullopt;
    }
    return Number(n, file, fmt::format("{} {}", what, name));
  };
  if (k == "uniform") {
    CheckKeys(node, {"distribution", "low", "high"}, file, what);
    d.kind = Distribution::Kind::kUniform;
    d.a = *num("low", true);
    d.b = *num("high", true);
  } else if (k == "normal") {
    CheckKeys(node, {"distribution", "mean", "sd", "low", "high"}, file, what);
    d.kind = Distribution::Kind::kNormal;
    d.a = *num("mean", true);
    d.b = *num("sd", true);
    d.low = num("low", false);
    d.high = num("high", false);
  } else if (k == "lognormal") {
    CheckKeys(node, {"distribution", "mu", "median", "sigma", "low", "high"}, file, what);
    d.kind = Distribution::Kind::kLognormal;
    const auto mu = num("mu", false), median = num("median", false);
    if (mu.has_value() == median.has_value())
      throw Error(fmt::format("{}: {}: lognormal distribution needs exactly one of 'mu' (mean of ln X) and 'median'",
                              Where(file, node), what));
    if (median && *median <= 0)
      throw Error(fmt::format("{}: {}: lognormal median must be > 0, got {}", Where(file, node), what, *median));
    d.a = mu ? *mu : std::log(*median);
    d.b = *num("sigma", true);
    d.low = num("low", false);
    d.high = num("high", false);
  } else if (k == "choice") {
    CheckKeys(node, {"distribution", "values", "weights"}, file, what);
    d.kind = Distribution::Kind::kChoice;
    const YAML::Node v = node["values"];
    if (!v || !v.IsSequence() || v.size() == 0)
      throw Error(fmt::format("{}: {}: choice distribution needs 'values', a non-empty list", Where(file, node), what));
    for (const auto& e : v) d.values.push_back(Text(e, file, what + " value"));
    if (const YAML::Node w = node["weights"]) {
      if (!w.IsSequence())
        throw Error(fmt::format("{}: {}: 'weights' must be a list of numbers", Where(file, w), what));
      for (const auto& e : w) d.weights.push_back(Number(e, file, what + " weight"));
    }
  } else {
    const std::vector<std::string> kinds = {"uniform", "normal", "lognormal", "choice"};
    throw Error(fmt::format("{}: {}: unknown distribution '{}' (expected {}){}", Where(file, kind), what, k,
                            Join(kinds), DidYouMean(kinds, k)));
  }
  try {
    ValidateDistribution(d, what);
  } catch (const Error& e) {
    throw Error(fmt::format("{}: {}", Where(file, node), e.what()));
  }
  return d;
}

// The run's scenario with these overrides loads and its mission keys hold
// together; throws what the scenario loader throws.
void CheckScenario(const SweepSpec& spec, const Schema& schema, const std::vector<std::string>& overrides) {
  const Config c = LoadConfig(schema, spec.scenario, overrides);
  RuntimeParamsFromConfig(c);
  vehicle::MissionParamsFromConfig(c);
}

}  // namespace

void ValidateDistribution(const Distribution& d, const std::string& what) {
  switch (d.kind) {
    case Distribution::Kind::kUniform:
      SELENE_THROW_UNLESS(std::isfinite(d.a) && std::isfinite(d.b) && d.a < d.b,
                          "{}: uniform needs low < high, got low {} and high {}", what, d.a, d.b);
      break;
    case Distribution::Kind::kNormal:
    case Distribution::Kind::kLognormal: {
      const char* sd = d.kind == Distribution::Kind::kNormal ? "sd" : "sigma";
      const char* name = d.kind == Distribution::Kind::kNormal ? "normal" : "lognormal";
      SELENE_THROW_UNLESS(std::isfinite(d.b) && d.b > 0, "{}: {} needs {} > 0, got {}", what, name, sd, d.b);
      if (d.low && d.high)
        SELENE_THROW_UNLESS(*d.low < *d.high, "{}: {} truncation needs low < high, got low {} and high {}", what, name,
                            *d.low, *d.high);
      if (d.kind == Distribution::Kind::kLognormal) {
        SELENE_THROW_UNLESS(!d.low || *d.low > 0, "{}: lognormal values are > 0; truncation low {} must be > 0", what,
                            *d.low);
        SELENE_THROW_UNLESS(!d.high || *d.high > 0, "{}: lognormal values are > 0; truncation high {} must be > 0",
                            what, *d.high);
      }
      const double kept = KeptMass(d);
      SELENE_THROW_UNLESS(kept >= kMinKeptMass,
                          "{}: the truncation [{}, {}] keeps only {:.2g} % of the {} distribution (at least {} % "
                          "needed); move the bounds or the centre",
                          what, d.low ? fmt::format("{}", *d.low) : "-inf", d.high ? fmt::format("{}", *d.high) : "inf",
                          100 * kept, name, 100 * kMinKeptMass);
      break;
    }
    case Distribution::Kind::kChoice:
      SELENE_THROW_UNLESS(!d.values.empty(), "{}: choice needs at least one value", what);
      if (!d.weights.empty()) {
        SELENE_THROW_UNLESS(d.weights.size() == d.values.size(), "{}: choice has {} values but {} weights", what,
                            d.values.size(), d.weights.size());
        double sum = 0;
        for (const double w : d.weights) {
          SELENE_THROW_UNLESS(std::isfinite(w) && w >= 0, "{}: choice weights must be >= 0, got {}", what, w);
          sum += w;
        }
        SELENE_THROW_UNLESS(sum > 0, "{}: choice weights sum to 0", what);
      }
      break;
  }
}

double DrawNumber(const Distribution& d, uint64_t seed, int64_t run, const std::string& key) {
  Stream s(seed, run, key);
  switch (d.kind) {
    case Distribution::Kind::kUniform:
      return d.a + (d.b - d.a) * s.Uniform();
    case Distribution::Kind::kNormal:
    case Distribution::Kind::kLognormal: {
      // truncation by rejection: at least kMinKeptMass is kept (checked at
      // load), so kMaxRejections tries fail with probability < e^-1000
      for (int k = 0; k < kMaxRejections; ++k) {
        double x = d.a + d.b * s.Normal();
        if (d.kind == Distribution::Kind::kLognormal) x = std::exp(x);
        if ((!d.low || x >= *d.low) && (!d.high || x <= *d.high)) return x;
      }
      throw Error(fmt::format("parameter '{}': no draw inside the truncation after {} tries", key, kMaxRejections));
    }
    case Distribution::Kind::kChoice: {
      const size_t n = d.values.size();
      if (d.weights.empty()) return static_cast<double>(std::min(n - 1, static_cast<size_t>(s.Uniform() * n)));
      double total = 0;
      for (const double w : d.weights) total += w;
      const double u = s.Uniform() * total;
      double acc = 0;
      for (size_t k = 0; k < n; ++k) {
        acc += d.weights[k];
        if (u < acc) return static_cast<double>(k);
      }
      for (size_t k = n; k-- > 0;)  // rounding: the last value with weight
        if (d.weights[k] > 0) return static_cast<double>(k);
      return 0;
    }
  }
  return 0;
}

Draw DrawParameter(const SweepParameter& p, uint64_t seed, int64_t run) {
  const double x = DrawNumber(p.dist, seed, run, p.key);
  if (p.dist.kind != Distribution::Kind::kChoice) return NumberDraw(x, p.type);
  Draw d{p.dist.values[static_cast<size_t>(x)], std::nullopt};
  if (IsNumeric(p.type)) {
    double v = 0;
    const auto [ptr, ec] = std::from_chars(d.text.data(), d.text.data() + d.text.size(), v);
    if (ec == std::errc() && ptr == d.text.data() + d.text.size()) d.number = v;
  }
  return d;
}

int64_t RunSeed(uint64_t seed, int64_t run) {
  Stream s(seed, run, "seed");
  return static_cast<int64_t>(s.Next() >> 1);
}

std::vector<std::string> RunOverrides(const SweepSpec& spec, int64_t run) {
  // first, so that the file's own set: report.plots wins
  std::vector<std::string> out;
  if (!spec.keep_run_plots) out.push_back("report.plots=false");
  out.insert(out.end(), spec.fixed.begin(), spec.fixed.end());
  for (const auto& p : spec.parameters) out.push_back(p.key + "=" + DrawParameter(p, spec.seed, run).text);
  out.push_back(fmt::format("seed={}", RunSeed(spec.seed, run)));
  return out;
}

std::string DescribeDistribution(const Distribution& d) {
  const auto trunc = [&] {
    if (!d.low && !d.high) return std::string();
    return fmt::format(" in [{}, {}]", d.low ? fmt::format("{}", *d.low) : "-inf",
                       d.high ? fmt::format("{}", *d.high) : "inf");
  };
  switch (d.kind) {
    case Distribution::Kind::kUniform: return fmt::format("uniform({}, {})", d.a, d.b);
    case Distribution::Kind::kNormal: return fmt::format("normal({}, {}){}", d.a, d.b, trunc());
    case Distribution::Kind::kLognormal:
      return fmt::format("lognormal(median {:.6g}, sigma {}){}", std::exp(d.a), d.b, trunc());
    case Distribution::Kind::kChoice: {
      std::string out = "choice(";
      for (size_t k = 0; k < d.values.size(); ++k)
        out += (k ? ", " : "") + d.values[k] + (d.weights.empty() ? "" : fmt::format(":{}", d.weights[k]));
      return out + ")";
    }
  }
  return "?";
}

SweepSpec LoadSweepFromString(const std::string& yaml, const std::filesystem::path& file, const Schema& schema) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    throw Error(fmt::format("{}:{}:{}: YAML syntax error: {}", file.string(), e.mark.line + 1, e.mark.column + 1, e.msg));
  }
  SELENE_THROW_UNLESS(root.IsMap(), "{}: expected a sweep file: a map with scenario, runs, seed, parameters, figures",
                      file.string());
  CheckKeys(root,
            {"name", "description", "scenario", "runs", "seed", "set", "backend", "parameters", "figures",
             "keep_run_plots"},
            file, "sweep file");
  SweepSpec spec;
  spec.file = std::filesystem::absolute(file);
  spec.name = root["name"] ? Text(root["name"], file, "name") : file.stem().string();

  const auto required = [&](const char* key) {
    const YAML::Node n = root[key];
    SELENE_THROW_UNLESS(n && !n.IsNull(), "{}: the sweep file needs '{}'", file.string(), key);
    return n;
  };
  const std::filesystem::path scen(Text(required("scenario"), file, "scenario"));
  spec.scenario = scen.is_absolute() ? scen : std::filesystem::absolute(file).parent_path() / scen;
  spec.scenario = spec.scenario.lexically_normal();
  SELENE_THROW_UNLESS(std::filesystem::is_regular_file(spec.scenario), "{}: scenario '{}': file not found ({})",
                      Where(file, root["scenario"]), scen.string(), spec.scenario.string());
  if (const YAML::Node k = root["keep_run_plots"]; k && !k.IsNull()) {
    const std::string t = Text(k, file, "keep_run_plots");
    SELENE_THROW_UNLESS(t == "true" || t == "false", "{}: keep_run_plots: expected true or false, got '{}'",
                        Where(file, k), t);
    spec.keep_run_plots = t == "true";
  }
  spec.runs = Integer(required("runs"), file, "runs", 1, 1'000'000);
  spec.seed = static_cast<uint64_t>(Integer(required("seed"), file, "seed", 0, INT64_MAX));

  // the keys every run shares
  std::set<std::string> fixed_keys;
  if (const YAML::Node set = root["set"]; set && !set.IsNull()) {
    SELENE_THROW_UNLESS(set.IsMap(), "{}: 'set' must be a map of scenario keys to values", Where(file, set));
    for (const auto& kv : set) {
      const YAML::Node k = kv.first, v = kv.second;
      const std::string key = Text(k, file, "set");
      SELENE_THROW_UNLESS(schema.Find(key) != nullptr, "{}: set: '{}' is not a scenario key{} (selene scenario schema "
                          "lists them)", Where(file, k), key,
                          schema.Suggest(key).empty() ? "" : fmt::format("; did you mean '{}'?", schema.Suggest(key)));
      SELENE_THROW_UNLESS(key != "seed", "{}: set: 'seed' is derived for each run from the sweep's seed; set the "
                          "sweep's 'seed' instead", Where(file, k));
      fixed_keys.insert(key);
      std::string value = Text(v, file, "set " + key);
      // a path in the sweep file is relative to the sweep file (each run
      // gets it as --set, which would read it against its working directory)
      if (schema.Find(key)->type == FieldType::kPath && !value.empty() && std::filesystem::path(value).is_relative())
        value = (spec.file.parent_path() / value).lexically_normal().string();
      spec.fixed.push_back(key + "=" + value);
    }
  }

  const YAML::Node params = required("parameters");
  SELENE_THROW_UNLESS(params.IsMap() && params.size() > 0,
                      "{}: 'parameters' must be a map of scenario keys to distributions", Where(file, params));
  for (const auto& kv : params) {
    const YAML::Node k = kv.first, v = kv.second;
    SweepParameter p;
    p.key = Text(k, file, "parameter");
    p.where = Where(file, k);
    const Field* f = schema.Find(p.key);
    if (f == nullptr) {
      if (schema.IsSection(p.key))
        throw Error(fmt::format("{}: parameter '{}' is a section, not a scenario key; name one of its keys ({})",
                                p.where, p.key, Join(schema.KeysUnder(p.key))));
      const std::string s = schema.Suggest(p.key);
      throw Error(fmt::format("{}: parameter '{}' is not a scenario key{} (selene scenario schema lists them)", p.where,
                              p.key, s.empty() ? "" : fmt::format("; did you mean '{}'?", s)));
    }
    SELENE_THROW_UNLESS(p.key != "seed", "{}: parameter 'seed': each run's seed is derived from the sweep's seed and "
                        "the run index; it cannot be drawn", p.where);
    SELENE_THROW_UNLESS(!fixed_keys.count(p.key), "{}: parameter '{}' is also under 'set'; give it one or the other",
                        p.where, p.key);
    for (const auto& q : spec.parameters)
      SELENE_THROW_UNLESS(q.key != p.key, "{}: parameter '{}' is given twice", p.where, p.key);
    p.type = f->type;
    p.dist = ParseDistribution(v, p, file);
    // numeric distributions only for numeric keys; the support inside the
    // key's range where it is bounded (uniform and truncations)
    if (p.dist.kind != Distribution::Kind::kChoice) {
      SELENE_THROW_UNLESS(IsNumeric(f->type),
                          "{}: parameter '{}' takes a {} value; only 'choice' draws it (e.g. {{distribution: choice, "
                          "values: [...]}})", p.where, p.key,
                          f->type == FieldType::kBool ? "true/false" : f->type == FieldType::kEnum ? "choice" : "text");
      const Distribution& d = p.dist;
      const double lo = d.kind == Distribution::Kind::kUniform ? d.a : d.low.value_or(-INFINITY);
      const double hi = d.kind == Distribution::Kind::kUniform ? d.b : d.high.value_or(INFINITY);
      const bool inside_lo = !d.low && d.kind != Distribution::Kind::kUniform ? true : lo >= f->min;
      const bool inside_hi = !d.high && d.kind != Distribution::Kind::kUniform ? true : hi <= f->max;
      SELENE_THROW_UNLESS(inside_lo && inside_hi,
                          "{}: parameter '{}': {} reaches outside the key's range {} (selene scenario schema)", p.where,
                          p.key, DescribeDistribution(d), RangeText(*f));
    } else {
      // each value as the key takes it
      for (const auto& value : p.dist.values) {
        try {
          std::vector<std::string> o = spec.fixed;
          o.push_back(p.key + "=" + value);
          CheckScenario(spec, schema, o);
        } catch (const Error& e) {
          throw Error(fmt::format("{}: parameter '{}': choice value '{}' is not valid for the scenario: {}", p.where,
                                  p.key, value, e.what()));
        }
      }
    }
    spec.parameters.push_back(std::move(p));
  }

  const YAML::Node figs = required("figures");
  SELENE_THROW_UNLESS(figs.IsSequence() && figs.size() > 0,
                      "{}: 'figures' must be a list of report.json fields (dotted paths, e.g. energy_consumed_Wh, "
                      "hazards.tip_margin_min_deg)", Where(file, figs));
  for (const auto& e : figs) {
    const std::string path = Text(e, file, "figure");
    const bool ok = !path.empty() && path.front() != '.' && path.back() != '.' && path.find("..") == std::string::npos;
    SELENE_THROW_UNLESS(ok, "{}: figure '{}': expected a dotted path into report.json (e.g. hazards.slope_max_deg)",
                        Where(file, e), path);
    SELENE_THROW_UNLESS(std::find(spec.figures.begin(), spec.figures.end(), path) == spec.figures.end(),
                        "{}: figure '{}' is listed twice", Where(file, e), path);
    spec.figures.push_back(path);
  }

  if (const YAML::Node b = root["backend"]; b && !b.IsNull()) {
    SELENE_THROW_UNLESS(b.IsMap(), "{}: 'backend' must be a map (kind: local or slurm, ...)", Where(file, b));
    CheckKeys(b, {"kind", "workers", "partition", "time_limit", "max_parallel", "sbatch_args"}, file, "backend");
    const std::string kind = b["kind"] ? Text(b["kind"], file, "backend kind") : "local";
    if (kind == "local") {
      spec.backend.kind = SweepBackend::Kind::kLocal;
    } else if (kind == "slurm") {
      spec.backend.kind = SweepBackend::Kind::kSlurm;
    } else {
      throw Error(fmt::format("{}: backend kind '{}': expected local or slurm{}", Where(file, b["kind"]), kind,
                              DidYouMean({"local", "slurm"}, kind)));
    }
    if (b["workers"]) spec.backend.workers = static_cast<int>(Integer(b["workers"], file, "backend workers", 0, 4096));
    if (b["partition"]) spec.backend.partition = Text(b["partition"], file, "backend partition");
    if (b["time_limit"]) spec.backend.time_limit = Text(b["time_limit"], file, "backend time_limit");
    if (b["max_parallel"])
      spec.backend.max_parallel = static_cast<int>(Integer(b["max_parallel"], file, "backend max_parallel", 0, 100000));
    if (const YAML::Node a = b["sbatch_args"]) {
      SELENE_THROW_UNLESS(a.IsSequence(), "{}: backend sbatch_args must be a list", Where(file, a));
      for (const auto& e : a) spec.backend.sbatch_args.push_back(Text(e, file, "backend sbatch_args"));
    }
  }

  // the fixed keys alone must give a valid scenario
  try {
    std::vector<std::string> o = spec.fixed;
    CheckScenario(spec, schema, o);
  } catch (const Error& e) {
    throw Error(fmt::format("{}: the scenario with the keys under 'set' is not valid: {}", file.string(), e.what()));
  }
  return spec;
}

SweepSpec LoadSweep(const std::filesystem::path& file, const Schema& schema) {
  std::error_code ec;
  SELENE_THROW_UNLESS(std::filesystem::is_regular_file(file, ec), "{}: sweep file not found", file.string());
  std::ifstream in(file, std::ios::binary);
  SELENE_THROW_UNLESS(static_cast<bool>(in), "{}: cannot open the sweep file", file.string());
  std::ostringstream text;
  text << in.rdbuf();
  return LoadSweepFromString(text.str(), file, schema);
}

void CheckRuns(const SweepSpec& spec, const Schema& schema) {
  for (int64_t run = 0; run < spec.runs; ++run) {
    for (const auto& p : spec.parameters) {
      if (p.dist.kind == Distribution::Kind::kChoice) continue;  // each value checked at load
      const Field* f = schema.Find(p.key);
      Draw d;
      try {
        d = DrawParameter(p, spec.seed, run);
      } catch (const Error& e) {
        throw Error(fmt::format("{}: run {}: {}", p.where, run, e.what()));
      }
      SELENE_THROW_UNLESS(*d.number >= f->min && *d.number <= f->max,
                          "{}: parameter '{}': run {} draws {} from {}, outside the key's range {}; truncate the "
                          "distribution (low, high) inside it",
                          p.where, p.key, run, d.text, DescribeDistribution(p.dist), RangeText(*f));
    }
    try {
      CheckScenario(spec, schema, RunOverrides(spec, run));
    } catch (const Error& e) {
      throw Error(fmt::format("{}: run {}: the scenario with its drawn keys is not valid: {}", spec.file.string(), run,
                              e.what()));
    }
  }
}

}  // namespace selene::sweep
