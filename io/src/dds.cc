#include "selene/io/dds.h"

#include <dds/dds.h>
#include <dds/ddsi/ddsi_serdata.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <fstream>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "ros2.h"
#include "ros2_schemas.h"
#include "selene/io/mcap.h"
#include "selene.h"
#include "selene/runtime/check.h"
#include "selene/runtime/data_dir.h"
#include "selene/runtime/log.h"
#include "selene/runtime/handoff.h"
#include "dds_internal.h"

// The participant: domain, ROS 2 node, names and frames, discovery.
namespace selene::io {

using namespace dds_internal;

const char* const kWheelNames[6] = {"fl", "fr", "ml", "mr", "rl", "rr"};

RosDistro RosDistroFromName(const std::string& name) {
  if (name == "humble") return RosDistro::kHumble;
  if (name == "jazzy") return RosDistro::kJazzy;
  throw Error(fmt::format("ROS 2 distribution '{}': expected humble (24-byte Gids) or jazzy (16-byte Gids, Iron "
                          "and later)", name));
}

size_t GidBytes(RosDistro d) { return d == RosDistro::kHumble ? 24 : 16; }

std::vector<FrameTransform> StaticTransforms(const RosFrames& f) {
  std::vector<FrameTransform> out;
  const std::string& pre = f.frame_prefix;
  out.push_back({"map", pre + "odom"});
  out.push_back({pre + "base_link", pre + "imu_link"});
  if (f.camera) {
    FrameTransform cam{pre + "base_link", pre + f.camera_name};
    for (int k = 0; k < 3; ++k) cam.translation[k] = f.camera_position[k];
    // pan about z, then tilt (+ up: a negative rotation about the panned y)
    double pan[4], tilt[4];
    AxisAngle(0, 0, 1, f.pan_rad, pan);
    AxisAngle(0, 1, 0, -f.tilt_rad, tilt);
    Multiply(pan, tilt, cam.rotation);
    out.push_back(cam);
    // REP-103's optical frame: x right (-y), y down (-z), z forward (x):
    // roll -90 deg, then yaw -90 deg
    FrameTransform optical{pre + f.camera_name, pre + f.camera_name + "_optical_frame"};
    const double optical_q[4] = {-0.5, 0.5, -0.5, 0.5};
    std::copy(optical_q, optical_q + 4, optical.rotation);
    out.push_back(optical);
  }
  return out;
}

std::filesystem::path LoopbackConfigFile() { return DataFile("io/config/cyclonedds-loopback.xml"); }

std::string RosTopic(const std::string& ns, const std::string& name) {
  return ns.empty() ? "rt/" + name : "rt/" + ns + "/" + name;
}

DdsParticipant::DdsParticipant(const DdsConfig& config) : config_(config) {
  SELENE_THROW_UNLESS(config.domain_id <= 230, "DDS domain id {} out of range [0, 230]", config.domain_id);
  SELENE_THROW_UNLESS(config.ns.empty() || (config.ns.front() != '/' && config.ns.back() != '/'),
                      "DDS namespace '{}': no slash at either end", config.ns);
  const std::filesystem::path file = config.config_file.empty() ? LoopbackConfigFile() : config.config_file;
  std::ifstream in(file);
  SELENE_THROW_UNLESS(static_cast<bool>(in), "{}: Cyclone DDS configuration not found", file.string());
  std::stringstream xml;
  xml << in.rdbuf();
  // An explicitly configured domain; if this process made it already (a
  // second participant on it), the participant joins the existing one.
  const dds_entity_t d = dds_create_domain(config.domain_id, xml.str().c_str());
  SELENE_THROW_UNLESS(d > 0 || d == DDS_RETCODE_PRECONDITION_NOT_MET, "{}: Cyclone DDS domain {}: {}", file.string(),
                      config.domain_id, DdsError(d));
  domain_ = d > 0 ? d : 0;
  // the user data every ROS 2 participant carries (rmw's security enclave,
  // the root one): rmw_fastrtps leaves a participant without it out of
  // the ROS 2 graph
  dds_qos_t* q = dds_create_qos();
  static constexpr char kEnclave[] = "enclave=/;";
  dds_qset_userdata(q, kEnclave, sizeof kEnclave - 1);
  participant_ = dds_create_participant(config.domain_id, q, nullptr);
  dds_delete_qos(q);
  SELENE_THROW_UNLESS(participant_ > 0, "DDS participant on domain {}: {}", config.domain_id,
                      DdsError(participant_));
  publications_ = dds_create_reader(participant_, DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr);
  SELENE_THROW_UNLESS(publications_ > 0, "DDS reader of DCPSPublication: {}", DdsError(publications_));
}

DdsParticipant::~DdsParticipant() {
  // The domain stays for the process (deleting it would take down every
  // other participant on it); the participant takes its readers, writers
  // and topics with it.
  dds_delete(participant_);
}

std::array<uint8_t, 16> DdsParticipant::Guid(int32_t entity) {
  dds_guid_t g;
  const dds_return_t rc = dds_get_guid(entity, &g);
  SELENE_THROW_UNLESS(rc == DDS_RETCODE_OK, "DDS entity {}: no GUID: {}", entity, DdsError(rc));
  std::array<uint8_t, 16> out;
  std::memcpy(out.data(), g.v, 16);
  return out;
}

std::map<std::string, int> DdsParticipant::ForeignWriters() const {
  dds_guid_t own;
  SELENE_DEMAND(dds_get_guid(participant_, &own) == DDS_RETCODE_OK);
  std::set<std::string> mine;
  std::map<std::string, int> others;
  // read, not take: every call sees the whole current set (a domain with
  // more endpoints than this is read in part), alive instances only
  constexpr size_t kMax = 4096;
  std::vector<void*> samples(kMax, nullptr);
  std::vector<dds_sample_info_t> info(kMax);
  const int n = dds_read_mask(publications_, samples.data(), info.data(), kMax, kMax,
                              DDS_ANY_SAMPLE_STATE | DDS_ANY_VIEW_STATE | DDS_ALIVE_INSTANCE_STATE);
  for (int k = 0; k < n; ++k) {
    if (!info[k].valid_data) continue;
    const auto* e = static_cast<const dds_builtintopic_endpoint_t*>(samples[k]);
    if (e->topic_name == nullptr) continue;
    if (std::memcmp(e->participant_key.v, own.v, sizeof own.v) == 0) {
      mine.insert(e->topic_name);
    } else {
      ++others[e->topic_name];
    }
  }
  if (n > 0) dds_return_loan(publications_, samples.data(), n);
  std::map<std::string, int> out;
  for (const auto& [topic, count] : others)
    if (mine.count(topic)) out[topic] = count;
  return out;
}

void DdsParticipant::AnnounceNode(const std::string& name) {
  const auto word = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; };
  const bool valid = !name.empty() && !std::isdigit(static_cast<unsigned char>(name[0])) &&
                     std::all_of(name.begin(), name.end(), word);
  SELENE_THROW_UNLESS(valid, "ROS 2 node name '{}': letters, digits and underscores, not starting with a digit", name);
  SELENE_THROW_UNLESS(graph_writer_ == 0, "DDS participant: node '{}' is announced already", node_name_);
  SELENE_THROW_UNLESS(name.size() <= 256 && config_.ns.size() < 256,
                      "ROS 2 node '{}' in namespace '{}': names are at most 256 characters (rmw_dds_common)", name,
                      config_.ns);
  node_name_ = name;
  const dds_topic_descriptor_t* desc = config_.ros_distro == RosDistro::kHumble
                                           ? &rmw_dds_common_msg_dds__ParticipantEntitiesInfo__desc
                                           : JazzyGraphDescriptor();
  dds_qos_t* q = LatchedQos();
  graph_writer_ = dds_create_writer(participant_, MakeTopic(participant_, desc, "ros_discovery_info"), q, nullptr);
  dds_delete_qos(q);
  SELENE_THROW_UNLESS(graph_writer_ > 0, "DDS writer on 'ros_discovery_info': {}", DdsError(graph_writer_));
  PublishGraph();
}

void DdsParticipant::AddToNode(int32_t entity, bool is_reader) {
  (is_reader ? readers_ : writers_).push_back(Guid(entity));
  if (graph_writer_ > 0) PublishGraph();
}

void DdsParticipant::PublishGraph() {
  // rmw's Gid: the entity's 16-byte GUID, zero-padded to the distribution's size
  const std::string ns = "/" + config_.ns;
  const auto write = [&](auto* info, auto gid_type_tag) {
    using Gid = decltype(gid_type_tag);
    const auto gid = [](const std::array<uint8_t, 16>& guid) {
      Gid g{};
      std::memcpy(g.data, guid.data(), 16);
      return g;
    };
    std::vector<Gid> readers, writers;
    for (const auto& r : readers_) readers.push_back(gid(r));
    for (const auto& w : writers_) writers.push_back(gid(w));
    info->gid = gid(Guid(participant_));
    auto& node = *info->node_entities_info_seq._buffer;
    // string<=256: checked in AnnounceNode
    std::snprintf(node.node_namespace, sizeof node.node_namespace, "%s", ns.c_str());
    std::snprintf(node.node_name, sizeof node.node_name, "%s", node_name_.c_str());
    node.reader_gid_seq = {static_cast<uint32_t>(readers.size()), static_cast<uint32_t>(readers.size()),
                           readers.data(), false};
    node.writer_gid_seq = {static_cast<uint32_t>(writers.size()), static_cast<uint32_t>(writers.size()),
                           writers.data(), false};
    const dds_return_t rc = dds_write(graph_writer_, info);
    SELENE_THROW_UNLESS(rc == DDS_RETCODE_OK, "DDS write on 'ros_discovery_info': {}", DdsError(rc));
  };
  if (config_.ros_distro == RosDistro::kHumble) {
    rmw_dds_common_msg_dds__NodeEntitiesInfo_ node{};
    rmw_dds_common_msg_dds__ParticipantEntitiesInfo_ info{};
    info.node_entities_info_seq = {1, 1, &node, false};
    write(&info, rmw_dds_common_msg_dds__Gid_{});
  } else {
    rmw_dds_common_jazzy_msg_dds__NodeEntitiesInfo_ node{};
    rmw_dds_common_jazzy_msg_dds__ParticipantEntitiesInfo_ info{};
    info.node_entities_info_seq = {1, 1, &node, false};
    write(&info, rmw_dds_common_jazzy_msg_dds__Gid_{});
  }
}

}  // namespace selene::io
