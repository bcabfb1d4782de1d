#include "selene/io/telemetry_log.h"

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <limits>

#include <gtest/gtest.h>

#include "selene/runtime/check.h"

namespace {

namespace fs = std::filesystem;
using selene::io::ReadTelemetryLog;
using selene::io::TelemetryLog;
using selene::io::TelemetrySample;

fs::path TempFile(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("selene_telemetry_log_" + std::to_string(getpid()));
  fs::create_directories(dir);
  return dir / name;
}

// Awkward doubles: every bit must come back.
TelemetrySample Sample(int k) {
  TelemetrySample s;
  s.stamp_s = 0.01 * (k + 1);
  s.x = std::nextafter(1.0 / 3.0 * k, 1e9);
  s.y = -1e-310 * k;  // subnormal
  s.z = 1.0e300 / (k + 1);
  s.yaw = std::sin(k);
  for (int w = 0; w < 6; ++w) {
    s.steer[w] = 0.1 * w - 0.3;
    s.wheel_speed[w] = k * 0.7 + w;
  }
  s.battery = true;
  s.battery_soc = 0.5 + 1e-17 * k;
  s.command_fresh = k % 2 == 0;
  s.commands_received = static_cast<uint64_t>(k) * 3;
  s.commands_rejected = static_cast<uint64_t>(k);
  return s;
}

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

std::string ErrorOf(const fs::path& p) {
  try {
    ReadTelemetryLog(p);
  } catch (const selene::Error& e) {
    return e.what();
  }
  return "";
}

TEST(TelemetryLog, LosslessLogReadsBackEveryBit) {
  const fs::path f = TempFile("exact.csv");
  {
    TelemetryLog log(f, /*lossless=*/true, /*queue_capacity=*/8);  // a small queue: Push must wait, not drop
    for (int k = 0; k < 5000; ++k) ASSERT_TRUE(log.Push(Sample(k)));
    log.Close();
    EXPECT_EQ(log.stats().written, 5000u);
    EXPECT_EQ(log.stats().dropped, 0u);
    EXPECT_TRUE(log.stats().error.empty());
  }
  const auto r = ReadTelemetryLog(f);
  EXPECT_FALSE(r.truncated);
  ASSERT_EQ(r.rows.size(), 5000u);
  for (int k : {0, 1, 17, 4999}) {
    const TelemetrySample s = Sample(k);
    const auto& row = r.rows[static_cast<size_t>(k)];
    EXPECT_EQ(row[0], s.stamp_s);
    EXPECT_EQ(row[1], s.x);
    EXPECT_EQ(row[2], s.y);
    EXPECT_EQ(row[3], s.z);
    EXPECT_EQ(row[6], s.yaw);
    EXPECT_EQ(row[13 + 5], s.steer[5]);
    EXPECT_EQ(row[19 + 2], s.wheel_speed[2]);
    EXPECT_EQ(row[25], s.battery_soc);
    EXPECT_EQ(row[26], s.command_fresh ? 1.0 : 0.0);
    EXPECT_EQ(row[27], static_cast<double>(s.commands_received));
  }
}

TEST(TelemetryLog, ALineCutShortIsLeftOutAndSaid) {
  const fs::path f = TempFile("cut.csv");
  {
    TelemetryLog log(f, true);
    for (int k = 0; k < 10; ++k) log.Push(Sample(k));
  }
  const std::string text = Slurp(f);
  std::ofstream(f, std::ios::binary) << text.substr(0, text.size() - 7);  // as a killed writer leaves it
  const auto r = ReadTelemetryLog(f);
  EXPECT_TRUE(r.truncated);
  EXPECT_EQ(r.rows.size(), 9u);
}

TEST(TelemetryLog, BadFilesNameFileAndLine) {
  const fs::path f = TempFile("bad.csv");
  {
    TelemetryLog log(f, true);
    for (int k = 0; k < 3; ++k) log.Push(Sample(k));
  }
  std::string text = Slurp(f);
  const size_t third = text.find('\n', text.find('\n', text.find('\n') + 1) + 1) + 1;  // start of line 4
  std::ofstream(f, std::ios::binary) << text.substr(0, third) << "0.5,1,2\n";
  EXPECT_EQ(ErrorOf(f), f.string() + ":4: 3 columns, expected 29");
  std::ofstream(f, std::ios::binary) << "time,x\n1,2\n";
  EXPECT_EQ(ErrorOf(f), f.string() + ":1: not a Selene telemetry log header");
  std::ofstream(f, std::ios::binary) << text.substr(0, third) << "0.5,abc" << text.substr(third + 9);
  EXPECT_NE(ErrorOf(f).find(f.string() + ":4: column 2 (x_m) is not a number"), std::string::npos) << ErrorOf(f);
  EXPECT_EQ(ErrorOf(TempFile("absent.csv")), TempFile("absent.csv").string() + ": telemetry log not found");
  try {
    TelemetryLog log("/nonexistent_dir/t.csv", true);
    ADD_FAILURE() << "no error";
  } catch (const selene::Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent_dir/t.csv: cannot create the telemetry log"),
              std::string::npos);
  }
}

// The disk fills (here: the file size limit, which fails writes with EFBIG
// as a full disk fails them with ENOSPC): the log stops with the error kept,
// counts the rest as lost, and what it wrote before stays readable. In a
// child process, so the limit does not reach this test runner.
TEST(TelemetryLog, AWriteErrorStopsTheLogAndKeepsWhatWasWritten) {
  const fs::path f = TempFile("full.csv");
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    std::signal(SIGXFSZ, SIG_IGN);
    rlimit lim{64 * 1024, 64 * 1024};
    if (setrlimit(RLIMIT_FSIZE, &lim) != 0) _exit(10);
    TelemetryLog log(f, true);
    for (int k = 0; k < 20000; ++k) log.Push(Sample(k));  // ~9 MB of lines
    log.Close();
    const auto s = log.stats();
    if (s.error.find(f.string() + ": write failed at t = ") != 0) _exit(11);
    if (s.error.find("File too large") == std::string::npos) _exit(12);
    if (s.written + s.lost != 20000 || s.written == 0 || s.lost == 0) _exit(13);
    if (ReadTelemetryLog(f).rows.size() != s.written) _exit(14);  // "written" is what reads back
    _exit(0);
  }
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "10: setrlimit, 11/12: the error, 13/14: the counts";
  EXPECT_LE(fs::file_size(f), 64u * 1024);
  const auto r = ReadTelemetryLog(f);  // what reached the file reads back (a cut last line left out)
  EXPECT_GT(r.rows.size(), 50u);
  EXPECT_EQ(r.rows.back()[0], Sample(static_cast<int>(r.rows.size()) - 1).stamp_s);
}

TEST(TelemetryLog, RealTimeLogDropsAndCountsWhenItsQueueIsFull) {
  const fs::path f = TempFile("drop.csv");
  TelemetryLog log(f, /*lossless=*/false, /*queue_capacity=*/4);
  int accepted = 0;
  for (int k = 0; k < 100000; ++k) accepted += log.Push(Sample(k));
  log.Close();
  const auto s = log.stats();
  EXPECT_EQ(s.written, static_cast<uint64_t>(accepted));
  EXPECT_EQ(s.written + s.dropped, 100000u);
  EXPECT_EQ(ReadTelemetryLog(f).rows.size(), s.written);
}

}  // namespace
