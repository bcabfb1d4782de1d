// Network faults: DDS and the operator console across an impaired link.
// netem_link (tests/interop/netem_link.cc) makes two network namespaces of
// the test's own joined by TUN devices and carries every packet between
// them through a seeded forwarder that drops, delays with jitter,
// duplicates, reorders and partitions (this kernel has no netem qdisc);
// `selene` runs in namespace A, the far side in B, Cyclone DDS pinned to
// the link's interface (netem0) by a configuration the test writes. No
// packet leaves the two namespaces.
//
//   NetemDds.*       a real-time `selene run` taking reliable commands from
//                    dds_fault_peer (tests/interop/dds_fault_peer.cc): under
//                    loss, jitter, duplication and reordering every command
//                    arrives, once and in order, while the best-effort
//                    /clock the peer receives loses about what the link
//                    drops; under a partition longer than the watchdog the
//                    rover is stopped within the watchdog's time and at
//                    rest until the link heals, and every command queued
//                    meanwhile arrives after it
//   NetemConsole.*   `selene drive` and its console page in headless
//                    Chromium (tests/hmi/console_check/reconnect.mjs): after
//                    a partition the page reconnects by itself and shows
//                    new frames
//
// Timings are reported, bounded only loosely (a loaded 2-core machine).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "../tools/cli_support.h"
#include "selene/io/dds.h"
#include "selene/io/mcap.h"
#include "selene/io/telemetry_log.h"
#include "support.h"

namespace {

namespace fs = std::filesystem;
using selene_test::ReadJson;
using selene_test::Slurp;

// Why the link cannot be made here, or empty.
std::string WhyNoLink() {
  if (geteuid() != 0) return "netem_link needs root (network namespaces and /dev/net/tun)";
  if (access("/dev/net/tun", R_OK | W_OK) != 0) return "no /dev/net/tun";
  return {};
}

// A path quoted for sh (built by appending: GCC 12 warns falsely on
// "'" + s + "'", -Wrestrict)
std::string Q(const fs::path& p) {
  std::string q = "'";
  q += p.string();
  q += '\'';
  return q;
}

struct LinkRun {
  int rc = -1;
  nlohmann::json link;  // netem_link's counters
};

// netem_link with `impairment` (its flags), command a in namespace A and b
// in B; the counters land in work/link.json.
LinkRun RunLink(const fs::path& work, const std::string& impairment, const std::string& a, const std::string& b,
                int timeout_s = 90) {
  std::ofstream(work / "a.sh") << a << "\n";
  std::ofstream(work / "b.sh") << b << "\n";
  LinkRun r;
  const auto res =
      selene_test::Run(selene_test::NetemLinkBinary() + " " + impairment + " --timeout " + std::to_string(timeout_s) +
                       " --json " + Q(work / "link.json") + " --a 'sh " + (work / "a.sh").string() + "' --b 'sh " +
                       (work / "b.sh").string() + "' 2> " + Q(work / "link.err"));
  r.rc = res.code;
  if (fs::exists(work / "link.json")) r.link = ReadJson(work / "link.json");
  return r;
}

// netem_link's 77: no namespace or TUN device here (its reason on stderr).
#define SKIP_UNLESS_LINK(run, work) \
  if ((run).rc == 77 && (run).link.is_null()) GTEST_SKIP() << Slurp((work) / "link.err")

// Cyclone DDS on the link's interface only (multicast for discovery).
void WriteCycloneConfig(const fs::path& file) {
  std::ofstream(file) << "<CycloneDDS><Domain id=\"any\"><General><Interfaces>"
                         "<NetworkInterface name=\"netem0\" multicast=\"true\"/>"
                         "</Interfaces></General></Domain></CycloneDDS>\n";
}

uint32_t Domain() { return 1 + static_cast<uint32_t>(getpid() % 200); }

// A real-time run taking DDS commands, recording them, its state at 100 Hz
// in telemetry.csv.
void WriteDdsScenario(const fs::path& work, double duration_s, double watchdog_ms) {
  std::ofstream(work / "s.yaml") << "time: {step_s: 0.01, duration_s: " << duration_s
                                 << "}\nloop: {mode: realtime}\n"
                                    "rover: {model: multibody, command: external, vehicle_file: "
                                 << selene_test::SourceDir()
                                 << "/vehicle/models/ler.yaml}\n"
                                    "io:\n  telemetry_log_hz: 100\n  dds: {enabled: true, record: true, domain_id: "
                                 << Domain() << ", namespace: netem" << getpid() << ", config_file: cyclone.xml, "
                                 << "watchdog_ms: " << watchdog_ms << ", clock_rate_hz: 100}\n";
}

std::string PeerCommand(const fs::path& work, const std::string& args) {
  return selene_test::DdsFaultPeerBinary() + " --config " + Q(work / "cyclone.xml") + " --domain " +
         std::to_string(Domain()) + " --ns netem" + std::to_string(getpid()) + " " + args + " > " +
         Q(work / "peer.json") + " 2> " + Q(work / "peer.err");
}

std::string SeleneCommand(const fs::path& work) {
  return "cd " + Q(work) + " && " + selene_test::SeleneBinary() + " run s.yaml --out out > selene.log 2>&1";
}

std::string Diagnosis(const fs::path& work) {
  return "\nlink: " + Slurp(work / "link.err") + "\npeer: " + Slurp(work / "peer.err") +
         "\nselene: " + Slurp(work / "selene.log");
}

// The numbers of the recorded commands (angular.z = k * 1e-4), and in
// *probes the peer's probes (zero Twists) before them.
std::vector<long> RecordedCommandNumbers(const fs::path& mcap, long* probes) {
  std::vector<long> k;
  *probes = 0;
  for (const auto& t : selene::io::ReadMcapTwists(mcap)) {
    const long n = t.error.empty() ? std::lround(t.angular_z * 1e4) : -1;
    if (n == 0 && k.empty() && t.linear_x == 0)
      ++*probes;
    else
      k.push_back(n);
  }
  return k;
}

// The /clock samples the run published with stamps in [from_ns, to_ns]:
// its recording's (the recorder is a reader in selene's own participant,
// so it has every one, whatever the link did). A Clock's CDR: 4 bytes of
// encapsulation, then sec (int32) and nanosec (uint32), little endian.
int64_t PublishedClocks(const fs::path& mcap, int64_t from_ns, int64_t to_ns) {
  const selene::io::McapContents rec = selene::io::ReadMcap(mcap);
  int64_t n = 0;
  for (const auto& m : rec.messages) {
    if (rec.channels.at(m.channel_id).topic != "/clock" || m.data.size() < 12) continue;
    int32_t sec = 0;
    uint32_t nsec = 0;
    std::memcpy(&sec, m.data.data() + 4, 4);
    std::memcpy(&nsec, m.data.data() + 8, 4);
    const int64_t t = int64_t{sec} * 1000000000 + nsec;
    n += t >= from_ns && t <= to_ns;
  }
  return n;
}

void PrintLink(const char* what, const nlohmann::json& l) {
  for (const char* d : {"a_to_b", "b_to_a"}) {
    const auto& s = l[d];
    std::printf(
        "%s %s: in %lu, dropped %lu (partition %lu), duplicated %lu, held back %lu, delivered %lu, out of "
        "order %lu\n",
        what, d, s["in"].get<uint64_t>(), s["dropped"].get<uint64_t>(), s["partition_dropped"].get<uint64_t>(),
        s["duplicated"].get<uint64_t>(), s["held_back"].get<uint64_t>(), s["delivered"].get<uint64_t>(),
        s["out_of_order"].get<uint64_t>());
  }
}

TEST(NetemDds, ReliableCommandsAllArriveInOrderAndBestEffortLossIsCounted) {
  if (const std::string why = WhyNoLink(); !why.empty()) GTEST_SKIP() << why;
  const fs::path work = selene_test::TempDir("dds");
  WriteCycloneConfig(work / "cyclone.xml");
  constexpr int kCommands = 100;
  constexpr double kLoss = 0.1;
  WriteDdsScenario(work, 10, 250);
  // every fault on the commands' way (B -> A); on the way back loss,
  // delay and duplication but no jitter or reordering (a best-effort
  // reader drops a sample that comes after a newer one: reordering there
  // would add its own losses to the link's)
  const LinkRun run = RunLink(
      work,
      "--loss " + std::to_string(kLoss) +
          " --delay-ms 30 --jitter-ms 20 --duplicate 0.05 --reorder 0.1 --ab jitter_ms=0 --ab reorder=0 --seed 7",
      SeleneCommand(work), PeerCommand(work, "--commands " + std::to_string(kCommands) + " --rate-hz 25 --linear 0.3"));
  SKIP_UNLESS_LINK(run, work);
  ASSERT_EQ(run.rc, 0) << Diagnosis(work);
  PrintLink("netem dds", run.link);
  const auto peer = nlohmann::json::parse(Slurp(work / "peer.json"));
  const auto j = ReadJson(work / "out/report.json");
  long probes = 0;
  const auto numbers = RecordedCommandNumbers(work / "out/dds.mcap", &probes);
  // best effort: the /clock samples published while the peer listened
  // (its first and last stamps) against those it received
  const auto& clk = peer["clock"];
  const int64_t received = clk["received"].get<int64_t>();
  const int64_t published =
      PublishedClocks(work / "out/dds.mcap", clk["first_ns"].get<int64_t>(), clk["last_ns"].get<int64_t>());
  const double clock_loss = 1 - static_cast<double>(received) / static_cast<double>(std::max<int64_t>(1, published));
  std::printf(
      "netem dds: %d commands sent (after %ld of %ld probes taken), %lu received, %zu recorded, acknowledged "
      "after %.2f s; /clock best effort: %ld published while the peer listened, %ld received (%.1f %% lost; %lu "
      "missing between its stamps, %lu backwards), %lu published of %ld ticks; link loss %.0f %% each way\n",
      kCommands, probes, peer["probes"].get<long>(), j["dds"]["commands_received"].get<uint64_t>(), numbers.size(),
      peer["acknowledged_s"].get<double>() - peer["sent_s"].get<double>(), published, received, 100 * clock_loss,
      clk["missing"].get<uint64_t>(), clk["backwards"].get<uint64_t>(), j["dds"]["clock_published"].get<uint64_t>(),
      j["ticks"].get<long>(), 100 * kLoss);

  // the link did impair: each fault seen on its way
  for (const char* d : {"a_to_b", "b_to_a"}) {
    const auto& s = run.link[d];
    EXPECT_GT(s["dropped"].get<uint64_t>(), 0u) << d;
    EXPECT_GT(s["duplicated"].get<uint64_t>(), 0u) << d;
    const double dropped = s["dropped"].get<double>() / s["in"].get<double>();
    EXPECT_NEAR(dropped, kLoss, 0.05) << d;
  }
  EXPECT_GT(run.link["b_to_a"]["out_of_order"].get<uint64_t>(), 0u);
  EXPECT_GT(run.link["b_to_a"]["held_back"].get<uint64_t>(), 0u);
  // reliable: every command arrived, once, in order
  EXPECT_TRUE(peer["all_acknowledged"].get<bool>());
  EXPECT_EQ(peer["write_failed"], 0);
  // (after the probes that found selene's reader: those before it had
  // matched the peer are never delivered)
  EXPECT_GE(probes, 1);
  EXPECT_LE(probes, peer["probes"].get<long>());
  EXPECT_EQ(j["dds"]["commands_received"], kCommands + probes);
  EXPECT_EQ(j["dds"]["commands_rejected"], 0);
  std::vector<long> expected(kCommands);
  for (int k = 0; k < kCommands; ++k) expected[k] = k + 1;
  EXPECT_EQ(numbers, expected);
  // best effort: the same link loses /clock samples, counted by the
  // receiver, at about the link's rate
  EXPECT_GT(received, 200);
  EXPECT_LE(received, published);
  EXPECT_EQ(clk["backwards"], 0);
  const double link_loss = run.link["a_to_b"]["dropped"].get<double>() / run.link["a_to_b"]["in"].get<double>();
  EXPECT_NEAR(clock_loss, kLoss, 0.05);
  EXPECT_NEAR(clock_loss, link_loss, 0.05);
  if (!::testing::Test::HasFailure()) fs::remove_all(work);
}

// A partition of 2 s, eight times the watchdog's 250 ms, while the peer
// drives at 0.4 m/s and goes on sending: the rover stops once the
// watchdog's time has passed since the last command, comes to rest before
// the link heals, and every command sent into the partition arrives, in
// order, after it. The run's own record says when (telemetry.csv, each
// tick: commands received, a fresh command or not, the velocity).
TEST(NetemDds, PartitionLongerThanTheWatchdogStopsTheRover) {
  if (const std::string why = WhyNoLink(); !why.empty()) GTEST_SKIP() << why;
  const fs::path work = selene_test::TempDir("partition");
  WriteCycloneConfig(work / "cyclone.xml");
  constexpr int kCommands = 120;
  constexpr double kWatchdogS = 0.25, kPartitionS = 2.0;
  WriteDdsScenario(work, 11, kWatchdogS * 1e3);
  const LinkRun run =
      RunLink(work, "--loss 0.02 --delay-ms 20 --jitter-ms 5 --duplicate 0.02 --seed 11", SeleneCommand(work),
              PeerCommand(work, "--commands " + std::to_string(kCommands) +
                                    " --rate-hz 20 --linear 0.4 --partition-after 50 "
                                    "--partition-ms " +
                                    std::to_string(kPartitionS * 1e3)));
  SKIP_UNLESS_LINK(run, work);
  ASSERT_EQ(run.rc, 0) << Diagnosis(work);
  PrintLink("netem partition", run.link);
  const auto peer = nlohmann::json::parse(Slurp(work / "peer.json"));
  const auto j = ReadJson(work / "out/report.json");
  long probes = 0;
  const auto numbers = RecordedCommandNumbers(work / "out/dds.mcap", &probes);

  // the run's ticks: the longest stretch without a new command that ends
  // in one (the partition; the run's end has none after it)
  const auto log = selene::io::ReadTelemetryLog(work / "out/telemetry.csv");
  const auto& cols = selene::io::TelemetryLogColumns();
  const auto col = [&](const char* name) {
    return static_cast<size_t>(std::find(cols.begin(), cols.end(), name) - cols.begin());
  };
  const size_t t_c = col("t_s"), vx_c = col("vx_m_s"), vy_c = col("vy_m_s"), fresh_c = col("command_fresh"),
               n_c = col("commands_received");
  const auto& rows = log.rows;
  ASSERT_GT(rows.size(), 500u);
  size_t best_from = 0, best_to = 0;  // rows [from, to): no new command; row `to` has one
  for (size_t from = 1, k = 1; k < rows.size(); ++k) {
    if (rows[k][n_c] == rows[k - 1][n_c]) continue;
    if (rows[k][t_c] - rows[from][t_c] > rows[best_to][t_c] - rows[best_from][t_c]) best_from = from, best_to = k;
    from = k;
  }
  // best_from - 1 took the last command before the cut
  ASSERT_GT(best_from, 0u);
  const double t_last = rows[best_from - 1][t_c], t_heal = rows[best_to][t_c];
  const auto speed = [&](size_t k) { return std::hypot(rows[k][vx_c], rows[k][vy_c]); };
  double t_stop = -1, t_rest = -1, v_before = speed(best_from - 1);
  for (size_t k = best_from; k < best_to; ++k) {
    if (t_stop < 0 && rows[k][fresh_c] == 0) t_stop = rows[k][t_c];
    if (t_stop >= 0 && t_rest < 0 && speed(k) < 0.02) t_rest = rows[k][t_c];
  }
  const double v_end = speed(rows.size() - 1);
  std::printf(
      "netem partition: %.2f s cut after command 50 (link dropped %lu packets in it); the last command taken at "
      "%.2f s, the watchdog's stop at %.2f s (%.0f ms after it; limit %.0f ms), at rest (< 0.02 m/s, from %.2f "
      "m/s) at %.2f s, the next command at %.2f s; %d sent, %lu received after %ld probes, %zu recorded; "
      "watchdog stops %lu; speed at the end %.3f m/s\n",
      kPartitionS, run.link["b_to_a"]["partition_dropped"].get<uint64_t>(), t_last, t_stop, 1e3 * (t_stop - t_last),
      1e3 * kWatchdogS, v_before, t_rest, t_heal, kCommands, j["dds"]["commands_received"].get<uint64_t>(), probes,
      numbers.size(), j["commands"]["watchdog_stops"].get<uint64_t>(), v_end);

  EXPECT_EQ(run.link["partitions"], 1);
  EXPECT_GT(run.link["b_to_a"]["partition_dropped"].get<uint64_t>(), 0u);
  EXPECT_GT(run.link["a_to_b"]["partition_dropped"].get<uint64_t>(), 0u);
  // the cut: about as long as the partition (its commands came after it)
  EXPECT_GT(t_heal - t_last, 0.75 * kPartitionS);
  // driving before it; stopped by the watchdog, not before its time and
  // within it (plus a tick and the loop's lateness on a loaded machine)
  EXPECT_GT(v_before, 0.1);
  ASSERT_GE(t_stop, 0) << "no stop during the partition";
  // (simulated time: cycles the loop skipped on a loaded machine shorten it)
  EXPECT_GE(t_stop - t_last, 0.5 * kWatchdogS);
  EXPECT_LE(t_stop - t_last, kWatchdogS + 0.25);
  ASSERT_GE(t_rest, 0) << "the rover still moving when the link healed";
  EXPECT_GE(j["commands"]["watchdog_stops"].get<uint64_t>(), 2u);  // the partition's, the end's
  EXPECT_LT(v_end, 0.02);
  // every command, those sent into the partition too, arrived once and in order
  EXPECT_TRUE(peer["all_acknowledged"].get<bool>());
  EXPECT_EQ(j["dds"]["commands_received"], kCommands + probes);
  std::vector<long> expected(kCommands);
  for (int k = 0; k < kCommands; ++k) expected[k] = k + 1;
  EXPECT_EQ(numbers, expected);
  if (!::testing::Test::HasFailure()) fs::remove_all(work);
}

// `selene drive` in namespace A, bound to the link's address; its page in
// headless Chromium in B. A partition of 6 s closes nothing (TCP waits it
// out), so the page must notice the silence, drop the connection and open
// a new one, which succeeds once the link heals; the frames then flow
// again. The console's link, across which it reconnects: 20 ms each way,
// jitter and a little loss.
TEST(NetemConsole, PageReconnectsAfterAPartitionAndShowsFramesAgain) {
  if (const std::string why = WhyNoLink(); !why.empty()) GTEST_SKIP() << why;
  if (std::system("command -v node >/dev/null 2>&1") != 0 || !fs::exists("/usr/bin/chromium"))
    GTEST_SKIP() << "node or chromium missing (tools/setup-deps installs them)";
  const fs::path work = selene_test::TempDir("console");
  constexpr double kPartitionS = 6;
  const std::string check_dir = selene_test::SourceDir() + "/tests/hmi/console_check";
  const std::string a = "cd " + Q(work) + " && " + selene_test::SeleneBinary() +
                        " drive --bind 10.77.0.1 --port 8765 --duration 120 --out out --set render.width=320 "
                        "--set render.height=240 --set render.window_m=256 > selene.log 2>&1 & echo $! > " +
                        Q(work / "selene.pid") + "; wait $!";
  const std::string b = "cd " + Q(check_dir) + " && node reconnect.mjs http://10.77.0.1:8765/ " +
                        std::to_string(kPartitionS) + " > " + Q(work / "page.json") + " 2> " + Q(work / "peer.err") +
                        "; kill -INT $(cat " + Q(work / "selene.pid") + ")";
  const LinkRun run = RunLink(work, "--loss 0.01 --delay-ms 20 --jitter-ms 5 --seed 3", a, b, 150);
  SKIP_UNLESS_LINK(run, work);
  // selene drive ends by the interrupt the far side sends when it is done
  ASSERT_EQ(run.link.value("status_a", -1), 130) << Diagnosis(work);
  PrintLink("netem console", run.link);
  const auto page = nlohmann::json::parse(Slurp(work / "page.json"));
  const auto j = ReadJson(work / "out/report.json");
  ASSERT_TRUE(page["error"].is_null()) << page.dump(2) << Diagnosis(work);
  std::printf(
      "netem console: %.0f s partition; the page saw it lost after %.2f s (%s), connected again %.2f s after "
      "the heal and showed 2 new frames of each view %.2f s after it; frames before %d/%d, after %d/%d "
      "(delayed/predicted); %d connects, %d losses; the server counted %ld connections\n",
      kPartitionS, page["lost_after_s"].get<double>(), page["lost_why"].get<std::string>().c_str(),
      page["connected_after_heal_s"].get<double>(), page["reconnected_after_heal_s"].get<double>(),
      page["frames_before"]["delayed"].get<int>(), page["frames_before"]["predicted"].get<int>(),
      page["frames_after"]["delayed"].get<int>(), page["frames_after"]["predicted"].get<int>(),
      page["connects"].get<int>(), page["losses"].get<int>(), j["drive"]["console"]["connections"].get<long>());
  EXPECT_TRUE(page["loaded"].get<bool>());
  EXPECT_GT(run.link["a_to_b"]["partition_dropped"].get<uint64_t>(), 0u);
  EXPECT_GT(run.link["b_to_a"]["partition_dropped"].get<uint64_t>(), 0u);
  // lost within the partition (the page's silence limit is 4 s), back after it
  EXPECT_LT(page["lost_after_s"].get<double>(), kPartitionS);
  EXPECT_GE(page["connects"].get<int>(), 2);
  EXPECT_GE(page["losses"].get<int>(), 1);
  EXPECT_LT(page["reconnected_after_heal_s"].get<double>(), 20);
  EXPECT_GE(j["drive"]["console"]["connections"].get<long>(), 2);
  if (!::testing::Test::HasFailure()) fs::remove_all(work);
}

}  // namespace
