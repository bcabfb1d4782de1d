// Selene's ROS 2 types checked against ROS 2's own definitions, not
// Selene's: the layout of each type is derived here from the official .msg
// files (tests/data/ros2_msgs, see SOURCES.md) -- field names, order, types,
// fixed and unbounded arrays, nested types, constants skipped -- and
//   1. compared field by field with io/idl/ros2.idl, and
//   2. used to decode the CDR bytes a plain Cyclone DDS peer receives on
//      /clock, /tf, /tf_static (as a late joiner) and ros_discovery_info,
//      and the ros2msg schemas of the MCAP recording.
// Neither the IDL nor its generated code is used to read the samples: a
// field in the wrong order, or of the wrong width, fails here.
#include <dds/dds.h>
#include <dds/ddsi/ddsi_serdata.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>

#include "ros2.h"
#include "selene/io/dds.h"
#include "dds_test_peer.h"
#include "selene/io/mcap.h"
#include "ros2_msg_layout.h"
#include "support.h"

// (its own namespace: the sanitizer presets compile the suite's files as
// one unit, beside dds_test.cc's helpers of the same names)
namespace selene::io::layout_test {
namespace {

using selene_test::CdrByMsg;
using selene_test::MsgField;
using selene_test::MsgLayout;
using selene_test::Primitives;
using selene_test::ReadMsg;

// ---- io/idl/ros2.idl ------------------------------------------------------------

struct IdlField {
  std::string type, name;  // type as written, scoped names made absolute
  int array_size = 0;      // name[N]
};

// Every struct of the IDL by its scoped name ("pkg::msg::dds_::Type_"), its
// fields in order. Handles what ros2.idl uses: nested modules, structs,
// sequences, bounded strings, fixed arrays.
std::map<std::string, std::vector<IdlField>> ReadIdl(const std::filesystem::path& file) {
  std::ifstream in(file);
  EXPECT_TRUE(static_cast<bool>(in)) << file;
  std::stringstream ss;
  std::string line;
  while (std::getline(in, line)) ss << line.substr(0, line.find("//")) << "\n";
  const std::string text = ss.str();
  std::map<std::string, std::vector<IdlField>> out;
  std::vector<std::string> scope;
  std::vector<bool> is_module;  // per open brace
  const std::regex token(R"(module\s+(\w+)\s*\{|struct\s+(\w+)\s*\{|\};|\}|([^;{}]+);)");
  std::string current;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), token); it != std::sregex_iterator(); ++it) {
    const std::smatch& m = *it;
    if (m[1].matched) {
      scope.push_back(m[1]);
    } else if (m[2].matched) {
      std::string s;
      for (const auto& x : scope) s += x + "::";
      current = s + m[2].str();
      out[current];
    } else if (m[3].matched) {
      std::string decl = std::regex_replace(m[3].str(), std::regex(R"(\s+)"), " ");
      decl = std::regex_replace(decl, std::regex(R"(^ | $)"), "");
      if (decl.empty() || current.empty()) continue;
      std::smatch d;
      if (!std::regex_match(decl, d, std::regex(R"((.+) (\w+)(?:\[(\d+)\])?)"))) {
        ADD_FAILURE() << file << ": cannot read the declaration '" << decl << "'";
        continue;
      }
      IdlField f;
      f.type = d[1];
      f.name = d[2];
      if (d[3].matched) f.array_size = std::stoi(d[3]);
      out[current].push_back(f);
    } else {  // a closing brace: of the struct, else of a module
      if (!current.empty()) {
        current.clear();
      } else if (!scope.empty()) {
        scope.pop_back();
      }
    }
  }
  return out;
}

// The IDL type rosidl gives a .msg primitive (rosidl_adapter's mapping).
std::string IdlPrimitive(const std::string& msg) {
  static const std::map<std::string, std::string> m = {
      {"bool", "boolean"},       {"byte", "octet"},          {"char", "octet"},
      {"int8", "int8"},          {"uint8", "octet"},         {"int16", "short"},
      {"uint16", "unsigned short"}, {"int32", "long"},       {"uint32", "unsigned long"},
      {"int64", "long long"},    {"uint64", "unsigned long long"}, {"float32", "float"},
      {"float64", "double"},     {"string", "string"}};
  return m.at(msg);
}

// "pkg/Type" in the IDL module `module` (rmw_dds_common_jazzy for Iron on).
std::string IdlName(const std::string& msg_type, const std::string& module = "") {
  const auto slash = msg_type.find('/');
  const std::string pkg = module.empty() ? msg_type.substr(0, slash) : module;
  return pkg + "::msg::dds_::" + msg_type.substr(slash + 1) + "_";
}

// Compares pkg/Type and every type it nests with the IDL; each difference
// is a failure naming the type and the field.
void CompareWithIdl(const std::map<std::string, std::vector<IdlField>>& idl, const std::string& type,
                    const std::string& distro = "", const std::string& module = "") {
  const MsgLayout msg = ReadMsg(type, type == "rmw_dds_common/Gid" ? distro : "");
  const std::string name = IdlName(type, module);
  ASSERT_TRUE(idl.count(name)) << name << " is not in io/idl/ros2.idl";
  const std::vector<IdlField>& fields = idl.at(name);
  ASSERT_EQ(fields.size(), msg.size()) << name << ": field count against the .msg";
  for (size_t k = 0; k < msg.size(); ++k) {
    const MsgField& m = msg[k];
    const IdlField& f = fields[k];
    SCOPED_TRACE(name + "." + m.name);
    EXPECT_EQ(f.name, m.name) << "field " << k;
    std::string element;
    if (Primitives().count(m.base)) {
      element = IdlPrimitive(m.base);
      if (m.string_bound > 0) element = "string<" + std::to_string(m.string_bound) + ">";
    } else {
      const bool same_module = m.base.substr(0, m.base.find('/')) == type.substr(0, type.find('/'));
      element = IdlName(m.base, same_module ? module : "");
      CompareWithIdl(idl, m.base, distro, same_module ? module : "");
    }
    // the IDL may name a type of its own module without the module
    const auto qualified = [&](std::string t) {
      const std::string own = name.substr(0, name.rfind("::") + 2);
      if (!t.empty() && t.find("::") == std::string::npos && idl.count(own + t)) t = own + t;
      return t;
    };
    switch (m.array) {
      case MsgField::kNone:
        EXPECT_EQ(qualified(f.type), element);
        EXPECT_EQ(f.array_size, 0);
        break;
      case MsgField::kFixed:
        EXPECT_EQ(qualified(f.type), element);
        EXPECT_EQ(f.array_size, m.array_size);
        break;
      case MsgField::kUnbounded: {
        std::smatch s;
        const bool seq = std::regex_match(f.type, s, std::regex(R"(sequence ?< ?(.+?) ?>)"));
        EXPECT_TRUE(seq) << f.type << " for " << m.base << "[]";
        if (seq) {
          EXPECT_EQ(qualified(s[1]), element);
        }
        break;
      }
      case MsgField::kBounded:
        EXPECT_EQ(f.type, "sequence<" + element + ", " + std::to_string(m.array_size) + ">");
        break;
    }
  }
}

// Every ROS 2 type Selene publishes or reads, and the graph's.
TEST(Ros2Layout, TheIdlMatchesTheOfficialMsgFilesFieldByField) {
  const auto idl = ReadIdl(selene_test::SourceDir() + "/io/idl/ros2.idl");
  for (const char* t : {"geometry_msgs/Twist", "geometry_msgs/TwistStamped", "nav_msgs/Odometry", "sensor_msgs/Imu",
                        "sensor_msgs/BatteryState", "sensor_msgs/CompressedImage", "sensor_msgs/CameraInfo",
                        "sensor_msgs/Joy", "rosgraph_msgs/Clock", "tf2_msgs/TFMessage"}) {
    SCOPED_TRACE(t);
    CompareWithIdl(idl, t);
  }
  CompareWithIdl(idl, "rmw_dds_common/ParticipantEntitiesInfo", "humble");
  CompareWithIdl(idl, "rmw_dds_common/ParticipantEntitiesInfo", "jazzy", "rmw_dds_common_jazzy");
}

// The comparison itself catches what it is for: two fields swapped, a
// width changed, a fixed array made a sequence.
TEST(Ros2Layout, TheComparisonCatchesAReorderedOrRetypedField) {
  const std::string good = "module geometry_msgs { module msg { module dds_ {\n"
                           "  struct Vector3_ { double x; double y; double z; };\n"
                           "  struct Quaternion_ { double x; double y; double z; double w; };\n"
                           "  struct Transform_ { Vector3_ translation; Quaternion_ rotation; };\n"
                           "}; }; };\n";
  const auto check = [](const std::string& text) {
    const std::filesystem::path f = selene_test::TempPath("t.idl");
    std::ofstream(f) << text;
    ::testing::TestPartResultArray failures;
    {
      ::testing::ScopedFakeTestPartResultReporter reporter(
          ::testing::ScopedFakeTestPartResultReporter::INTERCEPT_ONLY_CURRENT_THREAD, &failures);
      CompareWithIdl(ReadIdl(f), "geometry_msgs/Transform");
    }
    return failures.size();
  };
  EXPECT_EQ(check(good), 0);
  EXPECT_GT(check(std::regex_replace(good, std::regex("Vector3_ translation; Quaternion_ rotation"),
                                     "Quaternion_ rotation; Vector3_ translation")), 0);
  EXPECT_GT(check(std::regex_replace(good, std::regex("double w;"), "float w;")), 0);
  EXPECT_GT(check(std::regex_replace(good, std::regex("double z; double w;"), "double z;")), 0);
}


DdsConfig TestConfig(const std::string& name) { return selene_test::DdsTestConfig("layout", name); }
using selene_test::WaitFor;

// A peer that takes the serialized samples of a topic (the descriptor only
// names the type for matching; the bytes are decoded by the .msg layout).
struct RawReader {
  RawReader(DdsParticipant& p, const dds_topic_descriptor_t* desc, const std::string& topic, bool reliable,
            bool transient_local) {
    const dds_entity_t t = dds_create_topic(p.handle(), desc, topic.c_str(), nullptr, nullptr);
    r = selene_test::CreatePeerReader(p.handle(), t, reliable, transient_local);
  }
  bool Matched() const {
    dds_subscription_matched_status_t s;
    return dds_get_subscription_matched_status(r, &s) == 0 && s.current_count > 0;
  }
  std::vector<std::vector<uint8_t>> Take() {
    std::vector<std::vector<uint8_t>> out;
    struct ddsi_serdata* data[16];
    dds_sample_info_t infos[16];
    const dds_return_t n = dds_takecdr(r, data, 16, infos, 0);
    for (int k = 0; k < n; ++k) {
      if (infos[k].valid_data) {
        std::vector<uint8_t> bytes(ddsi_serdata_size(data[k]));
        ddsi_serdata_to_ser(data[k], 0, bytes.size(), bytes.data());
        out.push_back(std::move(bytes));
      }
      ddsi_serdata_unref(data[k]);
    }
    return out;
  }
  dds_entity_t r = 0;
};

double Num(const std::map<std::string, std::string>& m, const std::string& key) {
  EXPECT_TRUE(m.count(key)) << key;
  return m.count(key) ? std::stod(m.at(key)) : std::nan("");
}

TEST(Ros2Layout, APlainPeerDecodesClockTfAndLateTfStaticByTheMsgFiles) {
  const DdsConfig c = TestConfig("wire");
  DdsParticipant sim(c), peer(c);
  RawReader clock(peer, &rosgraph_msgs_msg_dds__Clock__desc, "rt/clock", false, false);
  RawReader tf(peer, &tf2_msgs_msg_dds__TFMessage__desc, "rt/tf", true, false);
  RosFrames frames;
  frames.wheels = true;
  for (int k = 0; k < 6; ++k) frames.hub[k] = {0.1 * k, -0.2 * k, 0.3};
  frames.camera = true;
  frames.camera_name = "navcam";
  frames.camera_position[2] = 2.0;
  DdsTelemetrySink sink(sim, 64, frames);
  ASSERT_TRUE(WaitFor([&] { return clock.Matched() && tf.Matched(); }));
  TelemetrySample s;
  s.topics = 1u << kOdom;
  sink.SetClock(4321.125);
  s.stamp_s = 4321.125;
  s.x = 1.5;
  s.y = 2.5;
  s.z = -0.75;
  s.wheel_angle[3] = 0.5;
  sink.Push(s);

  std::vector<std::vector<uint8_t>> clocks, tfs;
  ASSERT_TRUE(WaitFor([&] {
    for (auto& b : clock.Take()) clocks.push_back(std::move(b));
    for (auto& b : tf.Take()) tfs.push_back(std::move(b));
    return !clocks.empty() && !tfs.empty();
  }));
  const auto ck = CdrByMsg(clocks[0]).Decode("rosgraph_msgs/Clock");
  EXPECT_EQ(ck.at("clock.sec"), "4321");
  EXPECT_EQ(ck.at("clock.nanosec"), "125000000");
  const auto t = CdrByMsg(tfs[0]).Decode("tf2_msgs/TFMessage");
  EXPECT_EQ(t.at("transforms.size"), "13");
  EXPECT_EQ(t.at("transforms[0].header.frame_id"), "odom");
  EXPECT_EQ(t.at("transforms[0].child_frame_id"), "base_link");
  EXPECT_EQ(t.at("transforms[0].header.stamp.sec"), "4321");
  EXPECT_EQ(Num(t, "transforms[0].transform.translation.x"), 1.5);
  EXPECT_EQ(Num(t, "transforms[0].transform.translation.y"), 2.5);
  EXPECT_EQ(Num(t, "transforms[0].transform.translation.z"), -0.75);
  EXPECT_EQ(Num(t, "transforms[0].transform.rotation.w"), 1.0);
  EXPECT_EQ(t.at("transforms[7].child_frame_id"), "steer_mr_link");
  EXPECT_NEAR(Num(t, "transforms[7].transform.translation.y"), -0.6, 1e-15);
  EXPECT_EQ(t.at("transforms[8].child_frame_id"), "wheel_mr_link");
  EXPECT_NEAR(Num(t, "transforms[8].transform.rotation.y"), std::sin(0.25), 1e-15);
  EXPECT_NEAR(Num(t, "transforms[8].transform.rotation.w"), std::cos(0.25), 1e-15);

  // a late joiner on /tf_static
  RawReader late(peer, &tf2_msgs_msg_dds__TFMessage__desc, "rt/tf_static", true, true);
  std::vector<std::vector<uint8_t>> statics;
  ASSERT_TRUE(WaitFor([&] {
    for (auto& b : late.Take()) statics.push_back(std::move(b));
    return !statics.empty();
  }));
  ASSERT_EQ(statics.size(), 1u);
  const auto st = CdrByMsg(statics[0]).Decode("tf2_msgs/TFMessage");
  EXPECT_EQ(st.at("transforms.size"), "4");
  EXPECT_EQ(st.at("transforms[2].header.frame_id"), "base_link");
  EXPECT_EQ(st.at("transforms[2].child_frame_id"), "navcam");
  EXPECT_EQ(Num(st, "transforms[2].transform.translation.z"), 2.0);
  EXPECT_EQ(st.at("transforms[3].header.frame_id"), "navcam");
  EXPECT_EQ(st.at("transforms[3].child_frame_id"), "navcam_optical_frame");
  EXPECT_EQ(Num(st, "transforms[3].transform.rotation.x"), -0.5);
  EXPECT_EQ(Num(st, "transforms[3].transform.rotation.w"), 0.5);
}

// An image and its camera info, decoded by CompressedImage.msg, CameraInfo.msg
// and RegionOfInterest.msg.
TEST(Ros2Layout, APlainPeerDecodesAnImageAndItsCameraInfoByTheMsgFiles) {
  const DdsConfig c = TestConfig("camera");
  DdsParticipant sim(c), peer(c);
  RawReader image(peer, &sensor_msgs_msg_dds__CompressedImage__desc, RosTopic(c.ns, "mast_camera/image_raw/compressed"),
                  true, false);
  RawReader info(peer, &sensor_msgs_msg_dds__CameraInfo__desc, RosTopic(c.ns, "mast_camera/camera_info"), true, false);
  DdsCameraSink sink(sim, CameraModel{"mast_camera", 320, 240, 277.1, 277.2, 159.5, 119.5});
  ASSERT_TRUE(WaitFor([&] { return image.Matched() && info.Matched(); }));
  sink.Push(3.25, "jpeg", {0xFF, 0xD8, 0x42, 0xFF, 0xD9});
  std::vector<std::vector<uint8_t>> images, infos;
  ASSERT_TRUE(WaitFor([&] {
    for (auto& b : image.Take()) images.push_back(std::move(b));
    for (auto& b : info.Take()) infos.push_back(std::move(b));
    return !images.empty() && !infos.empty();
  }));
  const auto im = CdrByMsg(images[0]).Decode("sensor_msgs/CompressedImage");
  EXPECT_EQ(im.at("header.frame_id"), "mast_camera_optical_frame");
  EXPECT_EQ(im.at("header.stamp.sec"), "3");
  EXPECT_EQ(im.at("header.stamp.nanosec"), "250000000");
  EXPECT_EQ(im.at("format"), "jpeg");
  EXPECT_EQ(im.at("data.size"), "5");
  EXPECT_EQ(im.at("data[2]"), "66");
  const auto ci = CdrByMsg(infos[0]).Decode("sensor_msgs/CameraInfo");
  EXPECT_EQ(ci.at("header.frame_id"), "mast_camera_optical_frame");
  EXPECT_EQ(ci.at("width"), "320");
  EXPECT_EQ(ci.at("height"), "240");
  EXPECT_EQ(ci.at("distortion_model"), "plumb_bob");
  EXPECT_EQ(ci.at("d.size"), "5");
  EXPECT_EQ(Num(ci, "k[0]"), 277.1);
  EXPECT_EQ(Num(ci, "k[4]"), 277.2);
  EXPECT_EQ(Num(ci, "k[2]"), 159.5);
  EXPECT_EQ(Num(ci, "k[5]"), 119.5);
  EXPECT_EQ(Num(ci, "p[0]"), 277.1);
  EXPECT_EQ(Num(ci, "p[10]"), 1.0);
  EXPECT_EQ(ci.at("binning_x"), "0");
  EXPECT_EQ(ci.at("roi.do_rectify"), "0");
}

// ros_discovery_info in each distribution's layout: Humble's 24-byte Gids
// and Jazzy's 16-byte ones, each decoded by that distribution's Gid.msg.
TEST(Ros2Layout, RosDiscoveryInfoDecodesByEachDistributionsGid) {
  for (const RosDistro distro : {RosDistro::kHumble, RosDistro::kJazzy}) {
    const std::string name = distro == RosDistro::kHumble ? "humble" : "jazzy";
    SCOPED_TRACE(name);
    DdsConfig c = TestConfig("graph_" + name);
    c.domain_id = (c.domain_id + (distro == RosDistro::kHumble ? 0 : 17)) % 230;  // the two layouts never meet
    c.ros_distro = distro;
    DdsParticipant sim(c), peer(c);
    sim.AnnounceNode("selene");
    DdsTelemetrySink sink(sim);
    DdsCommandSource source(sim, RosTopic(c.ns, "cmd_vel"), {}, 0.25);
    // the peer's type has the distribution's layout under the ROS 2 name, as
    // a ROS 2 node of that distribution has it (a Humble reader cannot take
    // a Jazzy sample: Cyclone fails to convert it)
    const dds_topic_descriptor_t& j = rmw_dds_common_jazzy_msg_dds__ParticipantEntitiesInfo__desc;
    const dds_topic_descriptor_t jazzy = {j.m_size, j.m_align, j.m_flagset & ~DDS_TOPIC_XTYPES_METADATA, j.m_nkeys,
                                          "rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_", j.m_keys, j.m_nops,
                                          j.m_ops, j.m_meta, {nullptr, 0}, {nullptr, 0},
                                          j.restrict_data_representation};
    const dds_topic_descriptor_t* desc =
        distro == RosDistro::kHumble ? &rmw_dds_common_msg_dds__ParticipantEntitiesInfo__desc : &jazzy;
    RawReader graph(peer, desc, "ros_discovery_info", true, true);
    std::vector<std::vector<uint8_t>> got;
    ASSERT_TRUE(WaitFor([&] {
      for (auto& b : graph.Take()) got.push_back(std::move(b));
      return !got.empty();
    }));
    const auto g = CdrByMsg(got.back(), name).Decode("rmw_dds_common/ParticipantEntitiesInfo");
    EXPECT_EQ(g.at("gid.data.size"), std::to_string(GidBytes(distro)));
    const auto guid = DdsParticipant::Guid(sim.handle());
    for (int k = 0; k < 16; ++k) EXPECT_EQ(g.at("gid.data[" + std::to_string(k) + "]"), std::to_string(guid[k]));
    EXPECT_EQ(g.at("node_entities_info_seq.size"), "1");
    EXPECT_EQ(g.at("node_entities_info_seq[0].node_name"), "selene");
    EXPECT_EQ(g.at("node_entities_info_seq[0].node_namespace"), "/" + c.ns);
    EXPECT_EQ(g.at("node_entities_info_seq[0].reader_gid_seq.size"), "1");
    EXPECT_EQ(g.at("node_entities_info_seq[0].writer_gid_seq.size"), "8");
  }
}

// The recording's ros2msg schemas against the .msg files: each section's
// fields (comments, constants and defaults dropped) as in the official file.
TEST(Ros2Layout, TheRecordingsSchemasAreTheMsgFiles) {
  for (const RosDistro distro : {RosDistro::kHumble, RosDistro::kJazzy}) {
    const std::string name = distro == RosDistro::kHumble ? "humble" : "jazzy";
    SCOPED_TRACE(name);
    DdsConfig c = TestConfig("schemas_" + name);
    c.domain_id = (c.domain_id + (distro == RosDistro::kHumble ? 0 : 17)) % 230;  // the two layouts never meet
    c.ros_distro = distro;
    const std::filesystem::path f = selene_test::TempPath("schemas_" + name + ".mcap");
    std::set<std::string> gid_layouts;
    // the commands as Twist, and in the other pass as a lockstep controller's TwistStamped
    const bool stamped = distro == RosDistro::kJazzy;
    {
      // a message on every channel: the file's data section names only those
      DdsParticipant sim(c), peer(c);
      sim.AnnounceNode("selene");
      McapWriter w(f, "ros2");
      DdsRecorder recorder(sim, &w, RosTopic(c.ns, "cmd_vel"), "navcam", stamped);
      DdsTelemetrySink sink(sim);
      DdsCameraSink camera(sim, CameraModel{"navcam", 64, 48, 50, 50, 31.5, 23.5});
      const dds_entity_t topic = dds_create_topic(
          peer.handle(), stamped ? &geometry_msgs_msg_dds__TwistStamped__desc : &geometry_msgs_msg_dds__Twist__desc,
          RosTopic(c.ns, "cmd_vel").c_str(), nullptr, nullptr);
      const dds_entity_t writer = dds_create_writer(peer.handle(), topic, nullptr, nullptr);
      ASSERT_TRUE(WaitFor([&] {
        dds_publication_matched_status_t st;
        return dds_get_publication_matched_status(writer, &st) == 0 && st.current_count > 0;
      }));
      geometry_msgs_msg_dds__TwistStamped_ command{};
      command.header.frame_id = const_cast<char*>("base_link");
      if (stamped) {
        dds_write(writer, &command);
      } else {
        dds_write(writer, &command.twist);
      }
      TelemetrySample s;
      s.battery = true;
      sink.Push(s);
      sink.SetClock(1.0);
      camera.Push(1.0, "jpeg", {0xFF, 0xD8, 0xFF, 0xD9});
      // the command, seven telemetry topics, /tf_static, the graph, the image and its camera info
      ASSERT_TRUE(WaitFor([&] { return recorder.recorded() >= 12; }));
      std::this_thread::sleep_for(std::chrono::milliseconds(500));  // the graph may have come more than once
    }
    const McapContents m = ReadMcap(f);
    ASSERT_EQ(m.channels.size(), 12u);
    const bool command_channel = std::any_of(m.channels.begin(), m.channels.end(), [&](const auto& ch) {
      return ch.second.schema_name == (stamped ? "geometry_msgs/msg/TwistStamped" : "geometry_msgs/msg/Twist");
    });
    EXPECT_TRUE(command_channel);
    int sections = 0;
    std::set<std::string> without_file;
    for (const auto& [id, ch] : m.channels) {
      SCOPED_TRACE(ch.topic + " " + ch.schema_name);
      EXPECT_EQ(ch.schema_encoding, "ros2msg");
      const std::string top = std::regex_replace(ch.schema_name, std::regex("/msg/"), "/");
      if (top.rfind("selene_msgs/", 0) == 0) continue;  // Selene's own: no official file
      // sections: the top type, then "MSG: pkg/Type" after each separator line
      std::vector<std::pair<std::string, std::string>> parts;
      std::string type = top, body, line;
      std::istringstream in(ch.schema_data);
      while (std::getline(in, line)) {
        if (line.rfind("=====", 0) == 0) {
          parts.push_back({type, body});
          body.clear();
          type.clear();
        } else if (line.rfind("MSG: ", 0) == 0) {
          type = line.substr(5);
        } else {
          body += line + "\n";
        }
      }
      parts.push_back({type, body});
      for (const auto& [t, text] : parts) {
        const std::string gid_distro =
            t == "rmw_dds_common/Gid" ? (text.find("[24]") != std::string::npos ? "humble" : "jazzy") : "";
        if (!gid_distro.empty()) gid_layouts.insert(gid_distro);
        const auto slash = t.find('/');
        const std::filesystem::path file = selene_test::DataDir() / "ros2_msgs" /
                                           (t.substr(0, slash) + "_msg_" + t.substr(slash + 1) +
                                            (gid_distro.empty() ? "" : "." + gid_distro) + ".msg");
        if (!std::filesystem::exists(file)) {
          without_file.insert(t);
          continue;
        }
        // type and name of each field, in order, from the schema and from the file
        const auto fields = [](std::istream& text_in) {
          std::vector<std::string> out;
          std::string text_line;
          while (std::getline(text_in, text_line)) {
            std::istringstream words(text_line.substr(0, text_line.find('#')));
            std::string ty, n, rest;
            if (!(words >> ty >> n)) continue;
            std::getline(words, rest);
            if (n.find('=') != std::string::npos || rest.find('=') != std::string::npos) continue;  // a constant
            out.push_back(ty + " " + n);
          }
          return out;
        };
        std::istringstream schema(text);
        std::ifstream official(file);
        EXPECT_EQ(fields(schema), fields(official)) << "section " << t << " against " << file;
        ++sections;
      }
    }
    // JointState's .msg is not among the test data
    EXPECT_EQ(without_file, std::set<std::string>{"sensor_msgs/JointState"});
    EXPECT_EQ(gid_layouts, std::set<std::string>{name}) << "the graph's schema is the distribution's";
    EXPECT_GT(sections, 20);
  }
}

}  // namespace
}  // namespace selene::io::layout_test
