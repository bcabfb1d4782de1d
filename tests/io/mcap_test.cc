// MCAP recordings: Selene's writer against its reader, against corrupt
// input, and against an independent reader (@mcap/core, through node), and
// the DDS recorder on real traffic.
#include "selene/io/mcap.h"

#include <dds/dds.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "ros2.h"
#include "selene/io/dds.h"
#include "selene/runtime/check.h"
#include "support.h"

namespace selene::io {
namespace {

namespace fs = std::filesystem;

fs::path Temp(const std::string& name) {
  return selene_test::TempPath(name);
}

// Writes 3 channels x n messages at 1 ms steps, small chunks so that there
// are several.
void WriteSample(const fs::path& file, McapCompression c, int n) {
  McapWriter w(file, "ros2", c, 4096);
  const uint16_t s = w.AddSchema("geometry_msgs/msg/Twist", "ros2msg", "Vector3 linear\nVector3 angular\n");
  const uint16_t a = w.AddChannel(s, "/cmd_vel", "cdr", {{"k", "v"}});
  const uint16_t b = w.AddChannel(s, "/other", "cdr");
  const uint16_t z = w.AddChannel(0, "/raw", "json");
  for (int k = 0; k < n; ++k) {
    std::vector<uint8_t> data(52, static_cast<uint8_t>(k));
    data[0] = 0;
    data[1] = 1;
    w.Write(a, 1'000'000'000ULL + k * 1'000'000ULL, 999'000'000ULL + k * 1'000'000ULL, data.data(), data.size());
    if (k % 2 == 0) w.Write(b, 1'000'000'000ULL + k * 1'000'000ULL, 0, data.data(), 10);
    if (k % 5 == 0) w.Write(z, 1'000'000'000ULL + k * 1'000'000ULL, 0, "{}", 2);
  }
  w.Close();
}

TEST(Mcap, WriterAndReaderAgreeForEveryCompression) {
  for (const auto c : {McapCompression::kZstd, McapCompression::kLz4, McapCompression::kNone}) {
    const fs::path f = Temp("roundtrip.mcap");
    WriteSample(f, c, 300);
    const McapContents m = ReadMcap(f);
    EXPECT_EQ(m.profile, "ros2");
    ASSERT_EQ(m.channels.size(), 3u);
    EXPECT_EQ(m.channels.at(0).topic, "/cmd_vel");
    EXPECT_EQ(m.channels.at(0).schema_name, "geometry_msgs/msg/Twist");
    EXPECT_EQ(m.channels.at(0).schema_encoding, "ros2msg");
    EXPECT_EQ(m.channels.at(2).schema_name, "");
    ASSERT_EQ(m.messages.size(), 300u + 150u + 60u);
    EXPECT_EQ(m.messages[0].log_time_ns, 1'000'000'000ULL);
    EXPECT_EQ(m.messages[0].publish_time_ns, 999'000'000ULL);
    EXPECT_EQ(m.messages[0].data.size(), 52u);
    uint32_t seq = 0;
    for (const auto& msg : m.messages) {
      if (msg.channel_id == 0) {
        EXPECT_EQ(msg.sequence, seq++);
      }
    }
  }
}

TEST(Mcap, CorruptFilesNameTheOffset) {
  const fs::path f = Temp("corrupt.mcap");
  WriteSample(f, McapCompression::kZstd, 100);
  std::string bytes;
  {
    std::ifstream in(f, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  // cut in the middle of the data section
  std::ofstream(f, std::ios::binary | std::ios::trunc) << bytes.substr(0, bytes.size() / 2);
  try {
    ReadMcap(f);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(f.string() + ": offset "), std::string::npos) << e.what();
  }
  // a chunk whose uncompressed-size field is corrupt (2^58 bytes): refused
  // naming it, before anything is allocated for it (mcap_fuzz found it
  // asking the allocator for that much). The first chunk record follows the
  // magic and the header record: opcode, record length, then start, end
  // and the uncompressed size, each 8 bytes.
  {
    const auto u64 = [&](size_t at) {
      uint64_t v = 0;
      for (int k = 7; k >= 0; --k) v = v << 8 | static_cast<uint8_t>(bytes[at + k]);
      return v;
    };
    const size_t chunk = 8 + 1 + 8 + u64(9);
    ASSERT_EQ(bytes[chunk], '\x06') << "no chunk after the header";
    std::string bad = bytes;
    for (int k = 0; k < 8; ++k) bad[chunk + 1 + 8 + 16 + k] = k == 7 ? '\x04' : '\0';
    for (const bool recover : {false, true}) {
      std::ofstream(f, std::ios::binary | std::ios::trunc) << bad;
      try {
        ReadMcap(f, recover);
        FAIL();
      } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("chunk says it holds 288230376151711744 bytes uncompressed"),
                  std::string::npos) << e.what();
      }
    }
  }
  std::ofstream(f, std::ios::binary | std::ios::trunc) << "not an mcap file";
  EXPECT_THROW(ReadMcap(f), Error);
  EXPECT_THROW(ReadMcap(Temp("missing.mcap")), Error);
  EXPECT_THROW(McapWriter("/nonexistent/dir/x.mcap", "ros2"), Error);
}

// What a writer killed outright leaves: the bytes on disk while it is still
// open. With the chunk age limit everything older than that is there and
// reads back (recover); a cut inside a record is marked, not an error; the
// strict reader still refuses the cut file.
TEST(Mcap, AKilledWritersFileReadsBackToWithinTheChunkAge) {
  const fs::path f = Temp("killed.mcap");
  McapWriter w(f, "ros2", McapCompression::kZstd, 1 << 20);  // large chunks: only the age closes them
  w.set_max_chunk_age(0.2);
  const uint16_t s = w.AddSchema("geometry_msgs/msg/Twist", "ros2msg", "Vector3 linear\nVector3 angular\n");
  const uint16_t ch = w.AddChannel(s, "/cmd_vel", "cdr");
  std::vector<uint8_t> data(52, 7);
  data[0] = 0;
  data[1] = 1;
  const auto start = std::chrono::steady_clock::now();
  int written = 0;
  while (std::chrono::steady_clock::now() - start < std::chrono::milliseconds(1000)) {
    w.Write(ch, 1'000'000ULL * written, 0, data.data(), data.size());
    ++written;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  std::string on_disk;
  {
    std::ifstream in(f, std::ios::binary);
    on_disk.assign(std::istreambuf_iterator<char>(in), {});
  }
  const fs::path cut = Temp("killed_copy.mcap");
  std::ofstream(cut, std::ios::binary) << on_disk;
  const McapContents m = ReadMcap(cut, /*recover=*/true);
  EXPECT_FALSE(m.closed);
  EXPECT_FALSE(m.truncated);  // chunks are written whole
  ASSERT_FALSE(m.messages.empty());
  // every message older than the chunk age is there: 0.2 s at >= 2 ms a message is at most 100, with room
  EXPECT_GE(static_cast<int>(m.messages.size()), written - 150) << "of " << written;
  for (size_t k = 0; k < m.messages.size(); ++k) ASSERT_EQ(m.messages[k].log_time_ns, 1'000'000ULL * k);
  std::printf("killed writer: %zu of %d messages on disk\n", m.messages.size(), written);
  // the strict reader refuses a file its writer never closed, and says so
  try {
    ReadMcap(cut);
    FAIL() << "an unclosed recording was read as complete";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("never closed"), std::string::npos) << e.what();
  }
  // one byte short: the file ends inside its last record: read up to it, marked
  std::ofstream(cut, std::ios::binary | std::ios::trunc) << on_disk.substr(0, on_disk.size() - 1);
  const McapContents c = ReadMcap(cut, true);
  EXPECT_TRUE(c.truncated);
  EXPECT_FALSE(c.closed);
  EXPECT_GT(c.truncated_at, 8u);
  EXPECT_LT(c.truncated_at, on_disk.size());
  EXPECT_LE(c.messages.size(), m.messages.size());
  EXPECT_THROW(ReadMcap(cut), Error);
  // cut in the middle (inside a record or between two): fewer messages, never closed
  std::ofstream(cut, std::ios::binary | std::ios::trunc) << on_disk.substr(0, on_disk.size() / 2);
  const McapContents h = ReadMcap(cut, true);
  EXPECT_FALSE(h.closed);
  EXPECT_LT(h.messages.size(), m.messages.size());
  EXPECT_THROW(ReadMcap(cut), Error);
  w.Close();
  const McapContents whole = ReadMcap(f);
  EXPECT_TRUE(whole.closed);
  EXPECT_EQ(whole.messages.size(), static_cast<size_t>(written));
}

// The independent reader: @mcap/core's indexed reader (summary, chunk and
// message indexes) and its stream reader must both find what was written.
nlohmann::json ReadWithMcapCore(const fs::path& file) {
  const std::string cmd = "node " + selene_test::SourceDir() + "/tests/io/mcap_check/check.mjs " +
                          file.string() + " 2>&1";
  std::string out;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return {};
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, pipe)) > 0) out.append(buf, n);
  const int rc = pclose(pipe);
  EXPECT_EQ(rc, 0) << out;
  try {
    return nlohmann::json::parse(out);
  } catch (const std::exception&) {
    ADD_FAILURE() << "not JSON: " << out;
    return {};
  }
}

TEST(Mcap, AnIndependentReaderAgrees) {
  for (const auto c : {McapCompression::kZstd, McapCompression::kLz4}) {
    const fs::path f = Temp("independent.mcap");
    WriteSample(f, c, 300);
    const nlohmann::json j = ReadWithMcapCore(f);
    ASSERT_FALSE(j.is_null());
    EXPECT_EQ(j["profile"], "ros2");
    EXPECT_EQ(j["library"], "selene");
    ASSERT_EQ(j["schemas"].size(), 1u);
    EXPECT_EQ(j["schemas"][0]["name"], "geometry_msgs/msg/Twist");
    EXPECT_EQ(j["schemas"][0]["encoding"], "ros2msg");
    ASSERT_EQ(j["channels"].size(), 3u);
    EXPECT_EQ(j["statistics"]["messageCount"], 510);
    EXPECT_GT(j["statistics"]["chunkCount"].get<int>(), 1);
    EXPECT_EQ(j["chunkIndexes"], j["statistics"]["chunkCount"]);
    EXPECT_EQ(j["statistics"]["messageStartTime"], "1000000000");
    EXPECT_EQ(j["statistics"]["messageEndTime"], "1299000000");
    EXPECT_EQ(j["topics"]["/cmd_vel"]["count"], 300);
    EXPECT_EQ(j["topics"]["/other"]["count"], 150);
    EXPECT_EQ(j["topics"]["/raw"]["count"], 60);
    EXPECT_EQ(j["topics"]["/cmd_vel"]["first"], "1000000000");
    EXPECT_EQ(j["topics"]["/cmd_vel"]["last"], "1299000000");
    EXPECT_EQ(j["streamedMessages"], 510);
    EXPECT_TRUE(j["streamDone"].get<bool>());
  }
}

// The recorder on real DDS traffic: commands from a peer and the sink's
// telemetry, as CDR, in a file both readers open.
TEST(Mcap, DdsRecorderWritesCommandsAndTelemetryAsCdr) {
  DdsConfig c;
  c.domain_id = 1 + static_cast<uint32_t>(getpid() % 200);
  c.ns = "rec" + std::to_string(getpid());
  const fs::path f = Temp("dds.mcap");
  uint64_t clocks = 0;
  {
    DdsParticipant sim(c), peer(c);
    sim.AnnounceNode("selene");
    McapWriter w(f, "ros2");
    DdsRecorder recorder(sim, &w, RosTopic(c.ns, "cmd_vel"));
    DdsTelemetrySink sink(sim);
    const dds_entity_t topic = dds_create_topic(peer.handle(), &geometry_msgs_msg_dds__Twist__desc,
                                                RosTopic(c.ns, "cmd_vel").c_str(), nullptr, nullptr);
    dds_qos_t* q = dds_create_qos();
    dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
    const dds_entity_t writer = dds_create_writer(peer.handle(), topic, q, nullptr);
    dds_delete_qos(q);
    for (int k = 0; k < 200 && recorder.recorded() == 0; ++k) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      dds_publication_matched_status_t st;
      if (dds_get_publication_matched_status(writer, &st) == 0 && st.current_count >= 1) break;
    }
    for (int k = 0; k < 10; ++k) {
      geometry_msgs_msg_dds__Twist_ m{};
      m.linear.x = 0.1 * k;
      m.angular.z = -0.05 * k;
      dds_write(writer, &m);
      TelemetrySample s;
      s.stamp_s = k;
      s.x = k;
      sink.SetClock(k);
      sink.Push(s);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    for (int k = 0; k < 300 && sink.stats().published < 10; ++k)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    clocks = sink.stats().clock_published;  // the newest time each time: at most one a call
    // commands; odom, imu, joint_states, link_status, tf; tf_static and the graph at least once; the clocks
    for (int k = 0; k < 300 && recorder.recorded() < 10 + 10 * 5 + 2 + clocks; ++k)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const McapContents m = ReadMcap(f);
  std::map<std::string, int> counts;
  std::vector<std::pair<double, double>> twists;
  for (const auto& msg : m.messages) {
    const McapChannelInfo& ch = m.channels.at(msg.channel_id);
    ++counts[ch.topic];
    EXPECT_EQ(ch.message_encoding, "cdr");
    ASSERT_GE(msg.data.size(), 4u);
    EXPECT_EQ(msg.data[0], 0);  // CDR encapsulation: little-endian CDR
    EXPECT_EQ(msg.data[1], 1);
    if (ch.schema_name == "geometry_msgs/msg/Twist") {
      double v = 0, w = 0;
      DecodeTwistCdr(msg.data, &v, &w);
      twists.push_back({v, w});
    }
  }
  const std::string cmd = "/" + c.ns + "/cmd_vel";
  EXPECT_EQ(counts[cmd], 10);
  EXPECT_EQ(counts["/" + c.ns + "/odom"], 10);
  EXPECT_EQ(counts["/" + c.ns + "/imu"], 10);
  EXPECT_EQ(counts["/" + c.ns + "/joint_states"], 10);
  EXPECT_EQ(counts["/" + c.ns + "/selene/link_status"], 10);
  // the global topics, and the graph
  EXPECT_GE(clocks, 1u);
  EXPECT_LE(clocks, 10u);
  EXPECT_EQ(counts["/clock"], static_cast<int>(clocks));
  EXPECT_EQ(counts["/tf"], 10);
  EXPECT_EQ(counts["/tf_static"], 1);
  EXPECT_GE(counts["/ros_discovery_info"], 1);
  std::map<std::string, std::string> schema_of;
  for (const auto& [id, ch] : m.channels) schema_of[ch.topic] = ch.schema_name;
  EXPECT_EQ(schema_of["/clock"], "rosgraph_msgs/msg/Clock");
  EXPECT_EQ(schema_of["/tf"], "tf2_msgs/msg/TFMessage");
  EXPECT_EQ(schema_of["/tf_static"], "tf2_msgs/msg/TFMessage");
  EXPECT_EQ(schema_of["/ros_discovery_info"], "rmw_dds_common/msg/ParticipantEntitiesInfo");
  ASSERT_EQ(twists.size(), 10u);
  EXPECT_DOUBLE_EQ(twists[7].first, 0.7000000000000001);
  EXPECT_DOUBLE_EQ(twists[7].second, -0.35000000000000003);
  const nlohmann::json j = ReadWithMcapCore(f);
  EXPECT_EQ(j["topics"][cmd]["count"], 10);
  EXPECT_EQ(j["statistics"]["messageCount"], static_cast<int>(m.messages.size()));
  for (const auto& s : j["schemas"]) EXPECT_EQ(s["encoding"], "ros2msg");
}

}  // namespace
}  // namespace selene::io
