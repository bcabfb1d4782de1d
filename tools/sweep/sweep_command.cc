#include "sweep/sweep_command.h"

#include "report/json_file.h"

#include <fcntl.h>
#include <spawn.h>
#include <sched.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include <fmt/format.h>

#include "session/scenario_schema.h"
#include "report/plot.h"
#include "sweep/sweep_plot.h"
#include "sweep/sweep_stats.h"
#include "selene/runtime/check.h"
#include "selene/runtime/log.h"

extern char** environ;

namespace selene::sweep {
namespace fs = std::filesystem;
namespace {

using Clock = std::chrono::steady_clock;
constexpr size_t kLogTailBytes = 2000;

std::string RunName(int64_t run) { return fmt::format("{:04d}", run); }
fs::path RunDir(const fs::path& out, int64_t run) { return out / "runs" / RunName(run); }

// The last bytes of a file, from a line start where there is one.
std::string Tail(const fs::path& file, size_t bytes) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return {};
  in.seekg(0, std::ios::end);
  const auto size = static_cast<size_t>(std::max<std::streamoff>(0, in.tellg()));
  const size_t from = size > bytes ? size - bytes : 0;
  in.seekg(static_cast<std::streamoff>(from));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (from > 0) {
    const auto nl = text.find('\n');
    if (nl != std::string::npos && nl + 1 < text.size()) text = text.substr(nl + 1);
  }
  return text;
}

std::string LastLine(const std::string& text) {
  std::string t = text;
  while (!t.empty() && (t.back() == '\n' || t.back() == '\r')) t.pop_back();
  const auto nl = t.find_last_of("\r\n");
  return nl == std::string::npos ? t : t.substr(nl + 1);
}

std::optional<nlohmann::json> ReadJson(const fs::path& path) {
  std::ifstream in(path);
  if (!in) return std::nullopt;
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception&) {
    return std::nullopt;
  }
}

// This executable, for the child runs.
fs::path SelfBinary() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  SELENE_THROW_UNLESS(!ec, "cannot find this executable (/proc/self/exe: {})", ec.message());
  return p;
}

int CoresAvailable() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0) return std::max(1, CPU_COUNT(&set));
  return std::max(1u, std::thread::hardware_concurrency());
}

// Starts argv[0] (a path, or a name looked up on PATH) with stdout and
// stderr into `log` and stdin from /dev/null. Throws on failure to start.
pid_t Spawn(const std::vector<std::string>& args, const fs::path& log, bool search_path) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  pid_t pid = -1;
  const int rc = search_path ? posix_spawnp(&pid, argv[0], &fa, nullptr, argv.data(), environ)
                             : posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  SELENE_THROW_UNLESS(rc == 0, "cannot start {}: {}", args[0], std::strerror(rc));
  return pid;
}

int WaitPid(pid_t pid, int options, pid_t* which = nullptr) {
  int status = 0;
  pid_t r;
  do {
    r = waitpid(pid, &status, options);
  } while (r < 0 && errno == EINTR);
  SELENE_DEMAND_MSG(r >= 0, "waitpid: {}", std::strerror(errno));
  if (which) *which = r;
  return status;
}

fs::path FindOnPath(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::stringstream ss(path ? path : "");
  for (std::string dir; std::getline(ss, dir, ':');) {
    if (dir.empty()) continue;
    const fs::path p = fs::path(dir) / name;
    if (access(p.c_str(), X_OK) == 0) return p;
  }
  return {};
}

// The arguments of `selene run` for one run of the sweep.
std::vector<std::string> RunArgs(const fs::path& binary, const SweepSpec& spec, int64_t run, const fs::path& dir) {
  std::vector<std::string> a = {binary.string(), "run", spec.scenario.string(), "--batch", "--out", dir.string()};
  for (const auto& o : RunOverrides(spec, run)) {
    a.push_back("--set");
    a.push_back(o);
  }
  return a;
}

nlohmann::json DrawsJson(const SweepSpec& spec, int64_t run) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& p : spec.parameters) {
    const Draw d = DrawParameter(p, spec.seed, run);
    j[p.key] = d.number && p.dist.kind != Distribution::Kind::kChoice ? nlohmann::json(*d.number) : nlohmann::json(d.text);
  }
  return j;
}

// A run's record once its process has ended: run.json in its directory.
nlohmann::json FinishRun(const SweepSpec& spec, int64_t run, const fs::path& dir, int status, double wall_s) {
  nlohmann::json r = {{"run", run}, {"seed", RunSeed(spec.seed, run)}, {"parameters", DrawsJson(spec, run)},
                      {"wall_time_s", wall_s}};
  std::string error;
  if (WIFEXITED(status)) {
    r["exit_code"] = WEXITSTATUS(status);
    if (WEXITSTATUS(status) != 0) error = fmt::format("exit code {}", WEXITSTATUS(status));
  } else if (WIFSIGNALED(status)) {
    r["exit_code"] = nullptr;
    r["signal"] = WTERMSIG(status);
    error = fmt::format("killed by signal {} ({})", WTERMSIG(status), strsignal(WTERMSIG(status)));
  }
  if (error.empty()) {
    const auto report = ReadJson(dir / "report.json");
    if (!report) error = "no readable report.json";
    else if (report->contains("error") && !(*report)["error"].is_null())
      error = "the run reports an error: " + (*report)["error"].dump();
  }
  r["ok"] = error.empty();
  r["error"] = error.empty() ? nlohmann::json(nullptr) : nlohmann::json(error);
  r["log_tail"] = error.empty() ? std::string() : Tail(dir / "run.log", kLogTailBytes);
  report::WriteJsonFile(dir / "run.json", r);
  return r;
}

void PrepareRunDir(const fs::path& dir) {
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir, ec);
  SELENE_THROW_UNLESS(!ec, "{}: cannot create the run directory ({})", dir.string(), ec.message());
}

// ------------------------------------------------------------ local pool

void RunLocalPool(const SweepSpec& spec, const fs::path& out, int workers, const std::atomic<bool>* stop) {
  const fs::path binary = SelfBinary();
  struct Running {
    int64_t run;
    Clock::time_point start;
  };
  std::map<pid_t, Running> running;
  int64_t next = 0, done = 0, failed = 0;
  while (true) {
    while ((stop == nullptr || !stop->load()) && static_cast<int>(running.size()) < workers && next < spec.runs) {
      const fs::path dir = RunDir(out, next);
      PrepareRunDir(dir);
      const pid_t pid = Spawn(RunArgs(binary, spec, next, dir), dir / "run.log", false);
      running[pid] = {next, Clock::now()};
      ++next;
    }
    if (running.empty()) break;
    pid_t pid = -1;
    const int status = WaitPid(-1, 0, &pid);
    const auto it = running.find(pid);
    if (it == running.end()) continue;  // not one of ours
    const double wall = std::chrono::duration<double>(Clock::now() - it->second.start).count();
    const nlohmann::json r = FinishRun(spec, it->second.run, RunDir(out, it->second.run), status, wall);
    ++done;
    failed += !r["ok"].get<bool>();
    std::fprintf(stderr, "sweep: [%lld/%lld] run %s %s in %.1f s%s\n", static_cast<long long>(done),
                 static_cast<long long>(spec.runs), RunName(it->second.run).c_str(),
                 r["ok"].get<bool>() ? "ok" : "FAILED", wall,
                 r["ok"].get<bool>() ? "" : fmt::format(" ({})", r["error"].get<std::string>()).c_str());
    running.erase(it);
  }
  if (next < spec.runs) log::Warn("sweep stopped: {} of {} runs started", next, spec.runs);
}

// ------------------------------------------------------------ Slurm

std::string ShellQuote(const std::string& s) {
  std::string out = "'";
  for (const char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

void RunSlurm(const SweepSpec& spec, const fs::path& out, nlohmann::json* info) {
  const fs::path sbatch = FindOnPath("sbatch");
  SELENE_THROW_UNLESS(!sbatch.empty(),
                      "{}: backend slurm: sbatch is not on PATH; install Slurm's client commands (Debian: slurm-client) "
                      "and point SLURM_CONF at the cluster's slurm.conf, or use backend local",
                      spec.file.string());
  const fs::path dir = out / "slurm";
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir, ec);
  SELENE_THROW_UNLESS(!ec, "{}: cannot create ({})", dir.string(), ec.message());
  const fs::path script = dir / "sweep.sbatch";
  report::WriteTextFile(script, SlurmBatchScript(spec, SelfBinary(), out));
  std::vector<std::string> args = {sbatch.string(), "--parsable", "--wait"};
  args.insert(args.end(), spec.backend.sbatch_args.begin(), spec.backend.sbatch_args.end());
  args.push_back(script.string());
  const fs::path log = dir / "sbatch.log";
  const pid_t pid = Spawn(args, log, false);
  // the job id as soon as sbatch prints it; then wait for the array to end
  std::string job;
  int status = 0;
  while (true) {
    pid_t r = -1;
    status = WaitPid(pid, WNOHANG, &r);
    if (job.empty()) {
      std::ifstream in(log);
      std::string line;
      while (std::getline(in, line)) {
        const std::string id = line.substr(0, line.find(';'));
        if (!id.empty() && std::all_of(id.begin(), id.end(), ::isdigit)) {
          job = id;
          std::fprintf(stderr, "sweep: Slurm job array %s, %lld tasks; waiting for it to end\n", job.c_str(),
                       static_cast<long long>(spec.runs));
          break;
        }
      }
    }
    if (r == pid) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  (*info)["job_id"] = job.empty() ? nlohmann::json(nullptr) : nlohmann::json(job);
  (*info)["sbatch_exit_code"] = code;
  SELENE_THROW_UNLESS(!job.empty(), "{}: backend slurm: the submission failed (sbatch exit code {}): {}",
                      spec.file.string(), code, LastLine(Tail(log, kLogTailBytes)));
  if (code != 0)
    log::Warn("Slurm job {} ended with exit code {} (the highest of its tasks): some runs failed; see {}", job, code,
              (dir).string());
}

// ------------------------------------------------------------ aggregation

std::optional<double> FigureValue(const nlohmann::json& report, const std::string& path) {
  const nlohmann::json* j = &report;
  std::stringstream ss(path);
  for (std::string part; std::getline(ss, part, '.');) {
    if (!j->is_object() || !j->contains(part)) return std::nullopt;
    j = &(*j)[part];
  }
  if (j->is_boolean()) return j->get<bool>() ? 1.0 : 0.0;
  if (j->is_number()) {
    const double v = j->get<double>();
    if (std::isfinite(v)) return v;
  }
  return std::nullopt;
}

std::string Slug(const std::string& s) {
  std::string out = s;
  for (char& c : out)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '_' && c != '-') c = '_';
  return out;
}

nlohmann::json SummaryJson(const Summary& s) {
  return {{"n", s.n},     {"mean", s.mean}, {"sd", s.sd},   {"min", s.min},
          {"p5", s.p5},   {"p50", s.p50},   {"p95", s.p95}, {"max", s.max}};
}

// Whether a parameter's draws are numbers (for correlations).
bool HasNumbers(const SweepParameter& p) {
  return p.type == FieldType::kDouble || p.type == FieldType::kInt;
}

std::string G(const nlohmann::json& v) {
  if (!v.is_number()) return "-";
  return fmt::format("{:.5g}", v.get<double>());
}

}  // namespace

std::string SlurmBatchScript(const SweepSpec& spec, const fs::path& binary, const fs::path& out_dir) {
  const fs::path out = fs::absolute(out_dir);
  std::string s = "#!/bin/sh\n";
  s += fmt::format("# selene sweep {}: {} runs, one array task each\n", spec.file.string(), spec.runs);
  s += fmt::format("#SBATCH --job-name={}\n", Slug("selene-sweep-" + spec.name));
  s += fmt::format("#SBATCH --array=0-{}{}\n", spec.runs - 1,
                   spec.backend.max_parallel > 0 ? fmt::format("%{}", spec.backend.max_parallel) : "");
  s += fmt::format("#SBATCH --output={}\n", (out / "slurm" / "task-%a.out").string());
  s += "#SBATCH --ntasks=1\n#SBATCH --cpus-per-task=1\n";
  if (!spec.backend.partition.empty()) s += fmt::format("#SBATCH --partition={}\n", spec.backend.partition);
  if (!spec.backend.time_limit.empty()) s += fmt::format("#SBATCH --time={}\n", spec.backend.time_limit);
  s += fmt::format("exec {} sweep {} --out {} --task \"$SLURM_ARRAY_TASK_ID\"\n", ShellQuote(binary.string()),
                   ShellQuote(spec.file.string()), ShellQuote(out.string()));
  return s;
}

nlohmann::json AggregateSweep(const SweepSpec& spec, const fs::path& out, const nlohmann::json& backend,
                              double wall_time_s) {
  nlohmann::json runs = nlohmann::json::array();
  std::vector<std::vector<std::optional<double>>> fig(spec.figures.size());
  std::vector<std::vector<std::optional<double>>> par(spec.parameters.size());
  int64_t ok = 0;
  for (int64_t run = 0; run < spec.runs; ++run) {
    const fs::path dir = RunDir(out, run);
    std::optional<nlohmann::json> rec = ReadJson(dir / "run.json");
    if (!rec) {
      // no record: the run never finished (a Slurm task killed, a sweep
      // stopped early)
      rec = nlohmann::json{{"run", run}, {"seed", RunSeed(spec.seed, run)}, {"parameters", DrawsJson(spec, run)},
                           {"ok", false}, {"exit_code", nullptr},
                           {"error", "no record: the run did not finish"}};
      const fs::path task_out = out / "slurm" / fmt::format("task-{}.out", run);
      (*rec)["log_tail"] = Tail(fs::exists(task_out) ? task_out : dir / "run.log", kLogTailBytes);
    }
    const bool run_ok = rec->value("ok", false);
    ok += run_ok;
    std::optional<nlohmann::json> report;
    if (run_ok) report = ReadJson(dir / "report.json");
    nlohmann::json figures = nlohmann::json::object();
    for (size_t k = 0; k < spec.figures.size(); ++k) {
      std::optional<double> v;
      if (report) v = FigureValue(*report, spec.figures[k]);
      fig[k].push_back(v);
      figures[spec.figures[k]] = v ? nlohmann::json(*v) : nlohmann::json(nullptr);
    }
    (*rec)["figures"] = figures;
    for (size_t k = 0; k < spec.parameters.size(); ++k) {
      const Draw d = DrawParameter(spec.parameters[k], spec.seed, run);
      par[k].push_back(d.number);
    }
    runs.push_back(*rec);
  }
  const int64_t failed = spec.runs - ok;

  nlohmann::json figures = nlohmann::json::object(), corr = nlohmann::json::object();
  for (size_t k = 0; k < spec.figures.size(); ++k) {
    std::vector<double> v;
    for (const auto& x : fig[k])
      if (x) v.push_back(*x);
    nlohmann::json s = SummaryJson(Summarize(v));
    s["failed"] = failed;
    s["missing"] = ok - static_cast<int64_t>(v.size());  // runs that succeeded without this figure
    figures[spec.figures[k]] = s;
    nlohmann::json c = nlohmann::json::object();
    for (size_t p = 0; p < spec.parameters.size(); ++p) {
      std::vector<double> a, b;
      for (size_t r = 0; r < fig[k].size(); ++r)
        if (fig[k][r] && par[p][r]) a.push_back(*par[p][r]), b.push_back(*fig[k][r]);
      const auto rho = Correlation(a, b);
      c[spec.parameters[p].key] = rho ? nlohmann::json(*rho) : nlohmann::json(nullptr);
    }
    corr[spec.figures[k]] = c;
  }
  nlohmann::json params = nlohmann::json::object();
  for (size_t p = 0; p < spec.parameters.size(); ++p) {
    const SweepParameter& sp = spec.parameters[p];
    nlohmann::json j = {{"distribution", DescribeDistribution(sp.dist)}};
    if (sp.dist.kind == Distribution::Kind::kChoice) {
      nlohmann::json counts = nlohmann::json::object();
      for (const auto& v : sp.dist.values) counts[v] = 0;
      for (int64_t run = 0; run < spec.runs; ++run) {
        auto& c = counts[DrawParameter(sp, spec.seed, run).text];
        c = c.get<int>() + 1;
      }
      j["counts"] = counts;
    } else {
      std::vector<double> v;
      for (const auto& x : par[p])
        if (x) v.push_back(*x);
      j["drawn"] = SummaryJson(Summarize(v));
    }
    params[sp.key] = j;
  }
  // the figures' means for each value of each choice parameter
  nlohmann::json by_value = nlohmann::json::object();
  for (size_t p = 0; p < spec.parameters.size(); ++p) {
    const SweepParameter& sp = spec.parameters[p];
    if (sp.dist.kind != Distribution::Kind::kChoice) continue;
    nlohmann::json values = nlohmann::json::object();
    for (const auto& value : sp.dist.values) {
      nlohmann::json per = nlohmann::json::object();
      for (size_t k = 0; k < spec.figures.size(); ++k) {
        std::vector<double> v;
        for (int64_t run = 0; run < spec.runs; ++run)
          if (fig[k][static_cast<size_t>(run)] && DrawParameter(sp, spec.seed, run).text == value)
            v.push_back(*fig[k][static_cast<size_t>(run)]);
        const Summary sm = Summarize(v);
        per[spec.figures[k]] = {{"n", sm.n}, {"mean", sm.n ? nlohmann::json(sm.mean) : nlohmann::json(nullptr)}};
      }
      values[value] = per;
    }
    by_value[sp.key] = values;
  }
  nlohmann::json agg = {
      {"schema_version", 1},
      {"sweep", {{"file", spec.file.string()}, {"name", spec.name}, {"scenario", spec.scenario.string()},
                 {"runs", spec.runs}, {"seed", spec.seed}, {"set", spec.fixed}, {"figures", spec.figures}}},
      {"backend", backend},
      {"wall_time_s", wall_time_s},
      {"runs_ok", ok},
      {"runs_failed", failed},
      {"statistics", figures},
      {"parameters", params},
      {"correlation", corr},
      {"by_value", by_value},
      {"runs", runs},
  };
  report::WriteJsonFile(out / "sweep.json", agg);
  report::WriteTextFile(out / "summary.md", SummaryTable(agg));
  // the table as CSV
  std::string csv = "figure,mean,sd,min,p5,p50,p95,max,n,failed,missing\n";
  for (const auto& f : spec.figures) {
    const auto& s = figures[f];
    const auto num = [&](const char* k) { return s[k].is_number() && s["n"].get<int64_t>() > 0 ? fmt::format("{}", s[k].get<double>()) : ""; };
    csv += fmt::format("{},{},{},{},{},{},{},{},{},{},{}\n", f, num("mean"), num("sd"), num("min"), num("p5"),
                       num("p50"), num("p95"), num("max"), s["n"].get<int64_t>(), failed, s["missing"].get<int64_t>());
  }
  report::WriteTextFile(out / "summary.csv", csv);
  // plots: a histogram of each figure; its correlation with each numeric parameter
  std::vector<std::string> numeric;
  for (const auto& p : spec.parameters)
    if (HasNumbers(p)) numeric.push_back(p.key);
  for (size_t k = 0; k < spec.figures.size(); ++k) {
    std::vector<double> v;
    for (const auto& x : fig[k])
      if (x) v.push_back(*x);
    std::optional<report::HistogramMarks> marks;
    if (!v.empty()) {
      const Summary s = Summarize(v);
      marks = report::HistogramMarks{s.mean, s.p5, s.p95};
    }
    // no chart without something to show: a figure no run reported, or
    // correlations that do not exist (a figure that never varies)
    if (v.empty()) continue;
    report::WriteHistogram(out / fmt::format("hist_{}.png", Slug(spec.figures[k])),
                   fmt::format("{}: {} runs of {}", spec.figures[k], v.size(), spec.name), spec.figures[k], v, 0, marks,
                   "runs");
    bool any_r = false;
    for (const auto& key : numeric) any_r = any_r || corr[spec.figures[k]][key].is_number();
    if (any_r) {
      std::vector<std::optional<double>> r;
      for (const auto& key : numeric)
        r.push_back(corr[spec.figures[k]][key].is_number() ? std::optional<double>(corr[spec.figures[k]][key].get<double>())
                                                          : std::nullopt);
      WriteTornado(out / fmt::format("tornado_{}.png", Slug(spec.figures[k])),
                   fmt::format("{} vs the parameters", spec.figures[k]), numeric, r);
      // the figure against the parameter it goes with most
      size_t best = spec.parameters.size();
      double best_r = -1;
      for (size_t p = 0; p < spec.parameters.size(); ++p) {
        const auto& c = corr[spec.figures[k]][spec.parameters[p].key];
        if (c.is_number() && std::abs(c.get<double>()) > best_r) best_r = std::abs(c.get<double>()), best = p;
      }
      if (best < spec.parameters.size()) {
        std::vector<double> a, b;
        for (size_t run = 0; run < fig[k].size(); ++run)
          if (fig[k][run] && par[best][run]) a.push_back(*par[best][run]), b.push_back(*fig[k][run]);
        WriteScatter(out / fmt::format("scatter_{}.png", Slug(spec.figures[k])),
                     fmt::format("{} vs {} (r {:+.2f})", spec.figures[k], spec.parameters[best].key,
                                 corr[spec.figures[k]][spec.parameters[best].key].get<double>()),
                     spec.parameters[best].key, spec.figures[k], a, b);
      }
    }
  }
  return agg;
}

std::string SummaryTable(const nlohmann::json& a) {
  const auto& sw = a["sweep"];
  std::string s = fmt::format("# Sweep {}\n\n", sw["name"].get<std::string>());
  s += fmt::format("{} runs of `{}`, seed {}, backend {}; wall time {:.1f} s; {} ok, {} failed.\n\n",
                   sw["runs"].get<int64_t>(), sw["scenario"].get<std::string>(), sw["seed"].get<uint64_t>(),
                   a["backend"].value("kind", "?"), a["wall_time_s"].get<double>(), a["runs_ok"].get<int64_t>(),
                   a["runs_failed"].get<int64_t>());
  s += "| figure | mean | sd | p5 | p50 | p95 | n ok / failed |\n|---|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& f : sw["figures"]) {
    const auto& st = a["statistics"][f.get<std::string>()];
    const bool any = st["n"].get<int64_t>() > 0;
    const auto v = [&](const char* k) { return any ? G(st[k]) : std::string("-"); };
    std::string n = fmt::format("{} / {}", st["n"].get<int64_t>(), st["failed"].get<int64_t>());
    if (st["missing"].get<int64_t>() > 0) n += fmt::format(" ({} without it)", st["missing"].get<int64_t>());
    s += fmt::format("| {} | {} | {} | {} | {} | {} | {} |\n", f.get<std::string>(), v("mean"), v("sd"), v("p5"),
                     v("p50"), v("p95"), n);
  }
  s += "\n## Parameters\n\n| parameter | distribution | drawn mean | drawn min | drawn max |\n|---|---|---:|---:|---:|\n";
  for (const auto& [key, p] : a["parameters"].items()) {
    if (p.contains("drawn")) {
      s += fmt::format("| {} | {} | {} | {} | {} |\n", key, p["distribution"].get<std::string>(), G(p["drawn"]["mean"]),
                       G(p["drawn"]["min"]), G(p["drawn"]["max"]));
    } else {
      std::string counts;
      for (const auto& [v, c] : p["counts"].items()) counts += fmt::format("{}{}: {}", counts.empty() ? "" : ", ", v, c.get<int>());
      s += fmt::format("| {} | {} | {} | | |\n", key, p["distribution"].get<std::string>(), counts);
    }
  }
  // correlations: figure rows, parameter columns
  std::vector<std::string> keys;
  for (const auto& [key, p] : a["parameters"].items()) keys.push_back(key);
  s += "\n## Correlation (Pearson r, figure vs parameter)\n\n| figure |";
  for (const auto& k : keys) s += " " + k + " |";
  s += "\n|---|";
  for (size_t k = 0; k < keys.size(); ++k) s += "---:|";
  s += "\n";
  for (const auto& f : sw["figures"]) {
    s += "| " + f.get<std::string>() + " |";
    for (const auto& k : keys) {
      const auto& r = a["correlation"][f.get<std::string>()][k];
      s += r.is_number() ? fmt::format(" {:+.2f} |", r.get<double>()) : std::string(" - |");
    }
    s += "\n";
  }
  // choice parameters: each figure's mean (n) for each value
  for (const auto& [key, values] : a["by_value"].items()) {
    s += fmt::format("\n## By {} (figure mean, n runs)\n\n| figure |", key);
    for (const auto& [value, per] : values.items()) s += " " + value + " |";
    s += "\n|---|";
    for (size_t k = 0; k < values.size(); ++k) s += "---:|";
    s += "\n";
    for (const auto& f : sw["figures"]) {
      s += "| " + f.get<std::string>() + " |";
      for (const auto& [value, per] : values.items()) {
        const auto& c = per[f.get<std::string>()];
        s += c["mean"].is_number() ? fmt::format(" {} ({}) |", G(c["mean"]), c["n"].get<int64_t>()) : std::string(" - |");
      }
      s += "\n";
    }
  }
  bool header = false;
  for (const auto& r : a["runs"]) {
    if (r.value("ok", false)) continue;
    if (!header) {
      s += "\n## Failed runs\n\n| run | seed | error | last line of its log |\n|---:|---:|---|---|\n";
      header = true;
    }
    std::string last = LastLine(r.value("log_tail", std::string()));
    std::replace(last.begin(), last.end(), '|', '/');
    s += fmt::format("| {} | {} | {} | {} |\n", r["run"].get<int64_t>(), r["seed"].get<int64_t>(),
                     r["error"].is_string() ? r["error"].get<std::string>() : "?", last);
  }
  return s;
}

int SweepCommand(const SweepOptions& o) {
  const Schema& schema = session::ScenarioSchema();
  SweepSpec spec = LoadSweep(o.sweep_file, schema);
  if (o.backend) {
    if (*o.backend == "local") spec.backend.kind = SweepBackend::Kind::kLocal;
    else if (*o.backend == "slurm") spec.backend.kind = SweepBackend::Kind::kSlurm;
    else throw Error(fmt::format("--backend '{}': expected local or slurm", *o.backend));
  }
  if (o.workers) {
    SELENE_THROW_UNLESS(*o.workers >= 0, "--workers {}: expected 0 (the cores) or more", *o.workers);
    spec.backend.workers = *o.workers;
  }
  const fs::path out = fs::absolute(o.out_dir);
  std::error_code ec;
  fs::create_directories(out, ec);
  SELENE_THROW_UNLESS(!ec && fs::is_directory(out), "--out {}: cannot create the output directory ({})",
                      out.string(), ec ? ec.message() : "not a directory");

  if (o.task) {
    // one run, as a Slurm array task runs it: the same draws as the pool's
    const int64_t run = *o.task;
    SELENE_THROW_UNLESS(run >= 0 && run < spec.runs, "--task {}: the sweep {} has runs 0 .. {}", run,
                        spec.file.string(), spec.runs - 1);
    const fs::path dir = RunDir(out, run);
    PrepareRunDir(dir);
    const auto start = Clock::now();
    const pid_t pid = Spawn(RunArgs(SelfBinary(), spec, run, dir), dir / "run.log", false);
    const int status = WaitPid(pid, 0);
    const nlohmann::json r =
        FinishRun(spec, run, dir, status, std::chrono::duration<double>(Clock::now() - start).count());
    std::printf("run %s: %s\n", RunName(run).c_str(), r["ok"].get<bool>() ? "ok" : r["error"].get<std::string>().c_str());
    return r["ok"].get<bool>() ? 0 : 3;
  }

  nlohmann::json backend;
  const auto start = Clock::now();
  if (!o.aggregate_only) {
    // every run's draws and scenario checked before anything starts
    CheckRuns(spec, schema);
    fs::remove_all(out / "runs", ec);
    fs::create_directories(out / "runs", ec);
    if (spec.backend.kind == SweepBackend::Kind::kLocal) {
      const int workers = spec.backend.workers > 0 ? spec.backend.workers : CoresAvailable();
      backend = {{"kind", "local"}, {"workers", workers}};
      std::fprintf(stderr, "sweep: %lld runs of %s on %d local workers\n", static_cast<long long>(spec.runs),
                   spec.scenario.c_str(), workers);
      RunLocalPool(spec, out, workers, o.stop);
    } else {
      backend = {{"kind", "slurm"}, {"partition", spec.backend.partition}, {"time_limit", spec.backend.time_limit},
                 {"max_parallel", spec.backend.max_parallel}};
      RunSlurm(spec, out, &backend);
    }
  }
  double wall = std::chrono::duration<double>(Clock::now() - start).count();
  if (o.aggregate_only) {
    // the backend and the wall time of the sweep that ran, where it left them
    backend = {{"kind", "unknown (aggregated again)"}};
    if (const auto prev = ReadJson(out / "sweep.json"); prev && prev->contains("backend")) {
      backend = (*prev)["backend"];
      wall = prev->value("wall_time_s", wall);
    }
  }
  const nlohmann::json agg = AggregateSweep(spec, out, backend, wall);
  std::printf("%s", SummaryTable(agg).c_str());
  std::printf("\nsweep: %s (sweep.json, summary.md, summary.csv, hist_*.png, tornado_*.png, scatter_*.png)\n", out.c_str());
  return agg["runs_failed"].get<int64_t>() == 0 ? 0 : 3;
}

}  // namespace selene::sweep
