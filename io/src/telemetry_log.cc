#include "selene/io/telemetry_log.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <fstream>
#include <mutex>
#include <thread>

#include <fmt/format.h>

#include "selene/runtime/check.h"
#include "selene/runtime/handoff.h"
#include "selene/runtime/log.h"

namespace selene::io {
namespace {

std::vector<std::string> MakeColumns() {
  std::vector<std::string> c = {"t_s",     "x_m",      "y_m",      "z_m",      "roll_rad", "pitch_rad",
                                "yaw_rad", "vx_m_s",   "vy_m_s",   "vz_m_s",   "wx_rad_s", "wy_rad_s",
                                "wz_rad_s"};
  for (int k = 0; k < 6; ++k) c.push_back(fmt::format("steer{}_rad", k));
  for (int k = 0; k < 6; ++k) c.push_back(fmt::format("wheel_speed{}_rad_s", k));
  for (const char* n : {"battery_soc", "command_fresh", "commands_received", "commands_rejected"}) c.push_back(n);
  return c;
}

// One line; doubles in the shortest form that reads back to the same bits.
void AppendLine(const TelemetrySample& s, std::string* out) {
  auto it = std::back_inserter(*out);
  fmt::format_to(it, "{},{},{},{},{},{},{},{},{},{},{},{},{}", s.stamp_s, s.x, s.y, s.z, s.roll, s.pitch, s.yaw, s.vx,
                 s.vy, s.vz, s.wx, s.wy, s.wz);
  for (double v : s.steer) fmt::format_to(it, ",{}", v);
  for (double v : s.wheel_speed) fmt::format_to(it, ",{}", v);
  fmt::format_to(it, ",{},{},{},{}\n", s.battery ? s.battery_soc : 0.0, s.command_fresh ? 1 : 0, s.commands_received,
                 s.commands_rejected);
}

}  // namespace

const std::vector<std::string>& TelemetryLogColumns() {
  static const std::vector<std::string> columns = MakeColumns();
  return columns;
}

struct TelemetryLog::Impl {
  explicit Impl(size_t capacity) : queue(capacity) {}
  SpscQueue<TelemetrySample> queue;
  bool lossless = false;
  int fd = -1;
  std::thread writer;
  std::atomic<bool> closing{false};
  std::mutex wake_mutex;  // the writer sleeps on it when the queue is empty
  std::condition_variable wake;
  mutable std::mutex stats_mutex;
  TelemetryLogStats stats;
  std::atomic<uint64_t> dropped{0};
  bool failed = false;  // writer thread only
  std::string pending;  // formatted, not yet written (writer thread only)
  uint64_t pending_samples = 0;
  double last_stamp = 0;

  // Writes pending to the file; on an error keeps it, counts the samples lost.
  void Drain(const std::filesystem::path& file) {
    size_t done = 0;
    while (!failed && done < pending.size()) {
      const ssize_t n = ::write(fd, pending.data() + done, pending.size() - done);
      if (n > 0) {
        done += static_cast<size_t>(n);
        continue;
      }
      if (n < 0 && errno == EINTR) continue;
      failed = true;
      const std::string why = n < 0 ? std::strerror(errno) : "nothing written";
      // the time of the first sample that did not reach the file: its line starts after the last complete one
      const size_t line = pending.rfind('\n', done == 0 ? 0 : done - 1);
      const size_t first_lost = done == 0 || line == std::string::npos ? 0 : line + 1;
      const double t = first_lost < pending.size() ? std::strtod(pending.c_str() + first_lost, nullptr) : last_stamp;
      const std::string e = fmt::format("{}: write failed at t = {:.3f} s ({}): recording stopped", file.string(), t, why);
      log::Error("{}", e);
      std::lock_guard<std::mutex> lock(stats_mutex);
      stats.error = e;
    }
    // one line per sample: the complete lines that reached the file count as written
    const uint64_t complete =
        failed ? static_cast<uint64_t>(std::count(pending.begin(), pending.begin() + static_cast<std::ptrdiff_t>(done), '\n'))
               : pending_samples;
    std::lock_guard<std::mutex> lock(stats_mutex);
    stats.written += complete;
    stats.lost += pending_samples - complete;
    pending.clear();
    pending_samples = 0;
  }
};

TelemetryLog::TelemetryLog(const std::filesystem::path& file, bool lossless, size_t queue_capacity)
    : file_(file), impl_(std::make_unique<Impl>(queue_capacity)) {
  Impl& m = *impl_;
  m.lossless = lossless;
  m.fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  SELENE_THROW_UNLESS(m.fd >= 0, "{}: cannot create the telemetry log ({})", file.string(), std::strerror(errno));
  std::string header;
  for (const auto& c : TelemetryLogColumns()) header += (header.empty() ? "" : ",") + c;
  header += "\n";
  if (::write(m.fd, header.data(), header.size()) != static_cast<ssize_t>(header.size())) {
    const std::string e = std::strerror(errno);
    ::close(m.fd);
    throw Error(fmt::format("{}: cannot write the telemetry log ({})", file.string(), e));
  }
  m.writer = std::thread([this] {
    Impl& w = *impl_;
    auto last_flush = std::chrono::steady_clock::now();
    const auto period = std::chrono::duration<double>(kFlushPeriodS);
    TelemetrySample s;
    for (;;) {
      bool any = false;
      while (w.queue.TryPop(&s)) {
        any = true;
        w.last_stamp = s.stamp_s;
        if (w.failed) {
          std::lock_guard<std::mutex> lock(w.stats_mutex);
          ++w.stats.lost;
          continue;
        }
        AppendLine(s, &w.pending);
        ++w.pending_samples;
        if (w.pending.size() >= (1 << 16)) w.Drain(file_);
      }
      const auto now = std::chrono::steady_clock::now();
      if (now - last_flush >= period || w.pending.size() >= (1 << 16)) {
        w.Drain(file_);
        last_flush = now;
      }
      if (!any) {
        if (w.closing.load(std::memory_order_acquire) && w.queue.SizeApprox() == 0) break;
        std::unique_lock<std::mutex> lock(w.wake_mutex);
        w.wake.wait_for(lock, std::chrono::milliseconds(50));
      }
    }
    w.Drain(file_);
  });
}

TelemetryLog::~TelemetryLog() { Close(); }

bool TelemetryLog::Push(const TelemetrySample& sample) {
  Impl& m = *impl_;
  if (m.closing.load(std::memory_order_relaxed)) return false;
  while (!m.queue.TryPush(sample)) {
    if (!m.lossless) {
      m.dropped.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    m.wake.notify_one();
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  if (m.lossless && m.queue.SizeApprox() > m.queue.capacity() / 2) m.wake.notify_one();
  return true;
}

void TelemetryLog::Close() {
  Impl& m = *impl_;
  if (!m.writer.joinable()) return;
  m.closing.store(true, std::memory_order_release);
  m.wake.notify_one();
  m.writer.join();
  if (::close(m.fd) != 0) {
    std::lock_guard<std::mutex> lock(m.stats_mutex);
    if (m.stats.error.empty())
      m.stats.error = fmt::format("{}: close failed ({})", file_.string(), std::strerror(errno));
  }
  m.fd = -1;
}

TelemetryLogStats TelemetryLog::stats() const {
  std::lock_guard<std::mutex> lock(impl_->stats_mutex);
  TelemetryLogStats s = impl_->stats;
  s.dropped = impl_->dropped.load(std::memory_order_relaxed);
  return s;
}

TelemetryLogRows ReadTelemetryLog(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  SELENE_THROW_UNLESS(static_cast<bool>(in), "{}: telemetry log not found", file.string());
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  TelemetryLogRows out;
  const auto& columns = TelemetryLogColumns();
  size_t at = 0;
  int line = 0;
  while (at < text.size()) {
    const size_t end = text.find('\n', at);
    ++line;
    if (end == std::string::npos) {  // cut short: a write that never finished
      out.truncated = true;
      break;
    }
    const std::string l = text.substr(at, end - at);
    at = end + 1;
    if (line == 1) {
      std::string header;
      for (const auto& c : columns) header += (header.empty() ? "" : ",") + c;
      SELENE_THROW_UNLESS(l == header, "{}:1: not a Selene telemetry log header", file.string());
      continue;
    }
    std::vector<double> row;
    row.reserve(columns.size());
    const char* p = l.c_str();
    for (size_t k = 0; k < columns.size(); ++k) {
      char* next = nullptr;
      const double v = std::strtod(p, &next);  // subnormals read back too (ERANGE is no error here)
      SELENE_THROW_UNLESS(next != p, "{}:{}: column {} ({}) is not a number", file.string(), line,
                          k + 1, columns[k]);
      row.push_back(v);
      p = next;
      if (k + 1 < columns.size()) {
        SELENE_THROW_UNLESS(*p == ',', "{}:{}: {} columns, expected {}", file.string(), line, k + 1, columns.size());
        ++p;
      }
    }
    SELENE_THROW_UNLESS(*p == '\0', "{}:{}: more than {} columns", file.string(), line, columns.size());
    out.rows.push_back(std::move(row));
  }
  SELENE_THROW_UNLESS(line >= 1 && !(line == 1 && out.truncated), "{}: empty telemetry log (no header)",
                      file.string());
  return out;
}

}  // namespace selene::io
