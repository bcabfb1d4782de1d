// The run's telemetry as a CSV file (OUT/telemetry.csv), written by its own
// thread from a queue the loop fills without waiting (in real time) or
// without losing a sample (in batch, where the loop has no deadline and the
// file must be the same on every run of the same scenario and seed).
//
// Crash safety: what the writer has formatted reaches the kernel at least
// every kFlushPeriodS of wall time, so a process killed outright (SIGKILL)
// leaves a file readable up to within that time; ReadTelemetryLog drops a
// final line cut short. A write that fails (disk full, file size limit, I/O
// error) stops the recording with the error kept and every later sample
// counted as lost; the loop goes on.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "selene/io/dds.h"

namespace selene::io {

struct TelemetryLogStats {
  uint64_t written = 0;  // samples whose line reached the file
  uint64_t dropped = 0;  // the queue was full (real time only)
  uint64_t lost = 0;     // after a write error
  std::string error;     // the first write error, with the file and the sample time; empty: none
};

class TelemetryLog {
 public:
  static constexpr double kFlushPeriodS = 0.5;

  // Creates (truncates) file and writes the header line. Throws
  // selene::Error naming the file when it cannot.
  TelemetryLog(const std::filesystem::path& file, bool lossless, size_t queue_capacity = 4096);
  ~TelemetryLog();  // Close()
  TelemetryLog(const TelemetryLog&) = delete;
  TelemetryLog& operator=(const TelemetryLog&) = delete;

  // From the loop. Lossless: waits for room; otherwise false (and counted)
  // when the queue is full.
  bool Push(const TelemetrySample& sample);
  // Writes what is queued and closes the file. Idempotent.
  void Close();
  TelemetryLogStats stats() const;
  const std::filesystem::path& file() const { return file_; }

 private:
  struct Impl;
  std::filesystem::path file_;
  std::unique_ptr<Impl> impl_;
};

// The header line's column names, in order.
const std::vector<std::string>& TelemetryLogColumns();

struct TelemetryLogRows {
  std::vector<std::vector<double>> rows;  // TelemetryLogColumns() order
  bool truncated = false;                 // the last line was cut short (and left out)
};

// Reads a telemetry log back. Throws selene::Error naming the file and line
// for a wrong header or a malformed complete line.
TelemetryLogRows ReadTelemetryLog(const std::filesystem::path& file);

}  // namespace selene::io
