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

namespace selene::io {
namespace {

double SteadySeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string DdsError(dds_return_t rc) { return dds_strretcode(rc); }

// ROS 2's default QoS for topics: reliable, keep-last 10, volatile.
dds_qos_t* RosQos() {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 10);
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  return q;
}

dds_entity_t MakeTopic(dds_entity_t participant, const dds_topic_descriptor_t* desc, const std::string& name) {
  const dds_entity_t t = dds_create_topic(participant, desc, name.c_str(), nullptr, nullptr);
  SELENE_THROW_UNLESS(t > 0, "DDS topic '{}' ({}): {}", name, desc->m_typename, DdsError(t));
  return t;
}

void Stamp(builtin_interfaces_msg_dds__Time_* t, double seconds) {
  const double s = std::floor(seconds);
  t->sec = static_cast<int32_t>(s);
  t->nanosec = static_cast<uint32_t>(std::lround((seconds - s) * 1e9) % 1000000000L);
}

// yaw-pitch-roll (z-y-x) to a quaternion
void Quaternion(double yaw, double pitch, double roll, geometry_msgs_msg_dds__Quaternion_* q) {
  const double cy = std::cos(0.5 * yaw), sy = std::sin(0.5 * yaw), cp = std::cos(0.5 * pitch),
               sp = std::sin(0.5 * pitch), cr = std::cos(0.5 * roll), sr = std::sin(0.5 * roll);
  q->w = cr * cp * cy + sr * sp * sy;
  q->x = sr * cp * cy - cr * sp * sy;
  q->y = cr * sp * cy + sr * cp * sy;
  q->z = cr * cp * sy - sr * sp * cy;
}

// rotation about a unit axis (x, y, z) by angle, as a quaternion x, y, z, w
void AxisAngle(double x, double y, double z, double angle, double q[4]) {
  const double h = 0.5 * angle, sh = std::sin(h);
  q[0] = x * sh;
  q[1] = y * sh;
  q[2] = z * sh;
  q[3] = std::cos(h);
}

// a * b (apply b, then a), quaternions x, y, z, w
void Multiply(const double a[4], const double b[4], double out[4]) {
  const double x = a[3] * b[0] + a[0] * b[3] + a[1] * b[2] - a[2] * b[1];
  const double y = a[3] * b[1] - a[0] * b[2] + a[1] * b[3] + a[2] * b[0];
  const double z = a[3] * b[2] + a[0] * b[1] - a[1] * b[0] + a[2] * b[3];
  const double w = a[3] * b[3] - a[0] * b[0] - a[1] * b[1] - a[2] * b[2];
  out[0] = x;
  out[1] = y;
  out[2] = z;
  out[3] = w;
}

// A TransformStamped pointing into strings that outlive the write.
geometry_msgs_msg_dds__TransformStamped_ ToTransformStamped(const FrameTransform& f, double stamp_s) {
  geometry_msgs_msg_dds__TransformStamped_ t{};
  Stamp(&t.header.stamp, stamp_s);
  t.header.frame_id = const_cast<char*>(f.parent.c_str());
  t.child_frame_id = const_cast<char*>(f.child.c_str());
  t.transform.translation = {f.translation[0], f.translation[1], f.translation[2]};
  t.transform.rotation = {f.rotation[0], f.rotation[1], f.rotation[2], f.rotation[3]};
  return t;
}

// ROS 2's QoS presets for the global topics (rclcpp's ClockQoS, tf2_ros'
// DynamicBroadcasterQoS and StaticBroadcasterQoS).
dds_qos_t* ClockQos() {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  return q;
}
dds_qos_t* TfQos() {
  dds_qos_t* q = RosQos();
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 100);
  return q;
}
dds_qos_t* LatchedQos() {
  dds_qos_t* q = RosQos();  // reliable
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
  dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
  return q;
}

// Iron's and Jazzy's ParticipantEntitiesInfo (16-byte Gids) under the ROS 2
// type name: the same descriptor with its name changed and without the
// XTypes information of its own module name (rmw_cyclonedds and Fast DDS
// match ROS 2 types by name).
const dds_topic_descriptor_t* JazzyGraphDescriptor() {
  static const dds_topic_descriptor_t d = {
      rmw_dds_common_jazzy_msg_dds__ParticipantEntitiesInfo__desc.m_size,
      rmw_dds_common_jazzy_msg_dds__ParticipantEntitiesInfo__desc.m_align,
      rmw_dds_common_jazzy_msg_dds__ParticipantEntitiesInfo__desc.m_flagset & ~DDS_TOPIC_XTYPES_METADATA,
      rmw_dds_common_jazzy_msg_dds__ParticipantEntitiesInfo__desc.m_nkeys,
      rmw_dds_common_msg_dds__ParticipantEntitiesInfo__desc.m_typename,
      rmw_dds_common_jazzy_msg_dds__ParticipantEntitiesInfo__desc.m_keys,
      rmw_dds_common_jazzy_msg_dds__ParticipantEntitiesInfo__desc.m_nops,
      rmw_dds_common_jazzy_msg_dds__ParticipantEntitiesInfo__desc.m_ops,
      rmw_dds_common_jazzy_msg_dds__ParticipantEntitiesInfo__desc.m_meta,
      {nullptr, 0},
      {nullptr, 0},
      rmw_dds_common_jazzy_msg_dds__ParticipantEntitiesInfo__desc.restrict_data_representation,
  };
  return &d;
}

}  // namespace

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
  out.push_back({"map", "odom"});
  out.push_back({"base_link", "imu_link"});
  if (f.camera) {
    FrameTransform cam{"base_link", f.camera_name};
    for (int k = 0; k < 3; ++k) cam.translation[k] = f.camera_position[k];
    // pan about z, then tilt (+ up: a negative rotation about the panned y)
    double pan[4], tilt[4];
    AxisAngle(0, 0, 1, f.pan_rad, pan);
    AxisAngle(0, 1, 0, -f.tilt_rad, tilt);
    Multiply(pan, tilt, cam.rotation);
    out.push_back(cam);
    // REP-103's optical frame: x right (-y), y down (-z), z forward (x):
    // roll -90 deg, then yaw -90 deg
    FrameTransform optical{f.camera_name, f.camera_name + "_optical_frame"};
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

// ---- command source --------------------------------------------------------

std::string TwistRejection(const TwistValues& f, const CommandLimits& limits) {
  static const char* kNames[6] = {"linear.x", "linear.y", "linear.z", "angular.x", "angular.y", "angular.z"};
  for (int i = 0; i < 6; ++i)
    if (!std::isfinite(f[i])) return fmt::format("{} = {}", kNames[i], f[i]);
  if (std::abs(f[0]) > limits.max_linear_m_s)
    return fmt::format("linear.x = {} m/s beyond +-{}", f[0], limits.max_linear_m_s);
  if (std::abs(f[1]) > limits.max_linear_m_s)
    return fmt::format("linear.y = {} m/s beyond +-{}", f[1], limits.max_linear_m_s);
  if (std::abs(f[5]) > limits.max_angular_rad_s)
    return fmt::format("angular.z = {} rad/s beyond +-{}", f[5], limits.max_angular_rad_s);
  return {};
}

struct DdsCommandSource::Impl {
  struct Valid {
    double v = 0, w = 0, arrival_s = -1;
  };
  CommandLimits limits;
  double watchdog_s = 0.25;
  dds_entity_t topic = 0, reader = 0;
  dds_listener_t* listener = nullptr;
  TryLockBox<Valid> newest;
  std::atomic<uint64_t> received{0}, rejected{0};
  uint64_t watchdog_stops = 0;
  bool was_fresh = false;
  mutable std::mutex reason_mutex;
  std::string reason;
  std::unique_ptr<CommandValidator> validator;  // guarded by reason_mutex

  // On Cyclone's listener thread, for reader rd (the member `reader` may not
  // be assigned yet: the listener can run before dds_create_reader returns).
  void OnData(dds_entity_t rd) {
    void* samples[16] = {nullptr};
    dds_sample_info_t infos[16];
    for (;;) {
      const dds_return_t n = dds_take(rd, samples, infos, 16, 16);
      if (n <= 0) break;
      for (int k = 0; k < n; ++k) {
        if (!infos[k].valid_data) continue;
        ++received;
        const auto* t = static_cast<const geometry_msgs_msg_dds__Twist_*>(samples[k]);
        const TwistValues f = {t->linear.x, t->linear.y, t->linear.z, t->angular.x, t->angular.y, t->angular.z};
        std::string why = TwistRejection(f, limits);
        if (!why.empty()) {
          ++rejected;
          std::lock_guard<std::mutex> lock(reason_mutex);
          reason = std::move(why);
          continue;
        }
        newest.Set({t->linear.x, t->angular.z, SteadySeconds()});
        if (validator) {
          const double now = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
          const double stamp = infos[k].source_timestamp > 0 ? 1e-9 * static_cast<double>(infos[k].source_timestamp) : now;
          std::lock_guard<std::mutex> lock(reason_mutex);
          validator->OnVelocityCommand(t->linear.x, t->angular.z, stamp, now, 0);
        }
      }
      dds_return_loan(rd, samples, n);
    }
  }
  static void OnDataAvailable(dds_entity_t rd, void* arg) { static_cast<Impl*>(arg)->OnData(rd); }
};

DdsCommandSource::DdsCommandSource(DdsParticipant& p, const std::string& topic, const CommandLimits& limits,
                                   double watchdog_s, const ValidationRules* rules)
    : impl_(std::make_unique<Impl>()) {
  if (rules) {
    ValidationRules r = *rules;
    r.require_armed = false;  // ROS 2 teleop has no arming
    impl_->validator = std::make_unique<CommandValidator>(r);
  }
  SELENE_THROW_UNLESS(watchdog_s > 0 && watchdog_s <= 60, "command watchdog {} s must lie in (0, 60]", watchdog_s);
  SELENE_THROW_UNLESS(limits.max_linear_m_s > 0 && limits.max_angular_rad_s > 0, "command limits must be > 0");
  Impl& m = *impl_;
  m.limits = limits;
  m.watchdog_s = watchdog_s;
  m.topic = MakeTopic(p.handle(), &geometry_msgs_msg_dds__Twist__desc, topic);
  m.listener = dds_create_listener(&m);
  dds_lset_data_available(m.listener, &Impl::OnDataAvailable);
  dds_qos_t* q = RosQos();
  m.reader = dds_create_reader(p.handle(), m.topic, q, m.listener);
  dds_delete_qos(q);
  SELENE_THROW_UNLESS(m.reader > 0, "DDS reader on '{}': {}", topic, DdsError(m.reader));
  p.AddToNode(m.reader, /*is_reader=*/true);
}

DdsCommandSource::~DdsCommandSource() {
  dds_delete(impl_->reader);  // waits for a running listener call to end
  dds_delete_listener(impl_->listener);
}

LatchedCommand DdsCommandSource::Latch(double now_s) {
  Impl& m = *impl_;
  Impl::Valid v;
  LatchedCommand c;
  if (!m.newest.TryGet(&v)) v = m.newest.Get();  // the listener holds it only for a copy
  c.age_s = v.arrival_s < 0 ? -1 : now_s - v.arrival_s;
  c.fresh = v.arrival_s >= 0 && c.age_s <= m.watchdog_s;
  if (c.fresh) {
    c.v = v.v;
    c.w = v.w;
  }
  if (m.was_fresh && !c.fresh) ++m.watchdog_stops;
  m.was_fresh = c.fresh;
  return c;
}

CommandSourceStats DdsCommandSource::stats() const {
  return {impl_->received.load(), impl_->rejected.load(), impl_->watchdog_stops};
}

ValidationReport DdsCommandSource::validation() const {
  std::lock_guard<std::mutex> lock(impl_->reason_mutex);
  return impl_->validator ? impl_->validator->Report() : ValidationReport{};
}

std::string DdsCommandSource::last_rejection() const {
  std::lock_guard<std::mutex> lock(impl_->reason_mutex);
  return impl_->reason;
}

double CommandClockSeconds() { return SteadySeconds(); }

// ---- stamped commands (lockstep) ---------------------------------------------

struct DdsStampedCommandReader::Impl {
  dds_entity_t topic = 0, reader = 0;
  dds_listener_t* listener = nullptr;
  size_t capacity = 1024;
  std::mutex mutex;
  std::condition_variable arrived;
  std::deque<StampedTwist> queue;  // guarded by mutex
  std::atomic<uint64_t> received{0}, dropped{0};

  // On Cyclone's listener thread (rd: the reader, which the member may not
  // hold yet)
  void OnData(dds_entity_t rd) {
    void* samples[16] = {nullptr};
    dds_sample_info_t infos[16];
    for (;;) {
      const dds_return_t n = dds_take(rd, samples, infos, 16, 16);
      if (n <= 0) break;
      const double now = SteadySeconds();
      {
        std::lock_guard<std::mutex> lock(mutex);
        for (int k = 0; k < n; ++k) {
          if (!infos[k].valid_data) continue;
          ++received;
          const auto* t = static_cast<const geometry_msgs_msg_dds__TwistStamped_*>(samples[k]);
          if (queue.size() >= capacity) {
            ++dropped;
            continue;
          }
          const auto& v = t->twist;
          queue.push_back({t->header.stamp.sec, t->header.stamp.nanosec,
                           {v.linear.x, v.linear.y, v.linear.z, v.angular.x, v.angular.y, v.angular.z}, now});
        }
      }
      dds_return_loan(rd, samples, n);
      arrived.notify_one();
    }
  }
  static void OnDataAvailable(dds_entity_t rd, void* arg) { static_cast<Impl*>(arg)->OnData(rd); }
};

DdsStampedCommandReader::DdsStampedCommandReader(DdsParticipant& p, const std::string& topic, size_t capacity)
    : impl_(std::make_unique<Impl>()) {
  SELENE_THROW_UNLESS(capacity > 0, "stamped command queue on '{}': a capacity of 0", topic);
  Impl& m = *impl_;
  m.capacity = capacity;
  m.topic = MakeTopic(p.handle(), &geometry_msgs_msg_dds__TwistStamped__desc, topic);
  m.listener = dds_create_listener(&m);
  dds_lset_data_available(m.listener, &Impl::OnDataAvailable);
  dds_qos_t* q = RosQos();
  m.reader = dds_create_reader(p.handle(), m.topic, q, m.listener);
  dds_delete_qos(q);
  SELENE_THROW_UNLESS(m.reader > 0, "DDS reader on '{}': {}", topic, DdsError(m.reader));
  p.AddToNode(m.reader, /*is_reader=*/true);
}

DdsStampedCommandReader::~DdsStampedCommandReader() {
  dds_delete(impl_->reader);  // waits for a running listener call to end
  dds_delete_listener(impl_->listener);
}

bool DdsStampedCommandReader::Next(double timeout_s, StampedTwist* out) {
  Impl& m = *impl_;
  std::unique_lock<std::mutex> lock(m.mutex);
  if (!m.arrived.wait_for(lock, std::chrono::duration<double>(std::max(0.0, timeout_s)),
                          [&m] { return !m.queue.empty(); }))
    return false;
  *out = m.queue.front();
  m.queue.pop_front();
  return true;
}

uint32_t DdsStampedCommandReader::writers() const {
  dds_subscription_matched_status_t st;
  return dds_get_subscription_matched_status(impl_->reader, &st) == DDS_RETCODE_OK ? st.current_count : 0;
}

uint64_t DdsStampedCommandReader::received() const { return impl_->received.load(); }
uint64_t DdsStampedCommandReader::dropped() const { return impl_->dropped.load(); }

// ---- telemetry sink --------------------------------------------------------

struct DdsTelemetrySink::Impl {
  explicit Impl(size_t capacity) : queue(capacity) {}
  SpscQueue<TelemetrySample> queue;
  bool on_caller = false;  // Delivery::kCaller: no thread, no queue
  dds_entity_t participant = 0;
  std::atomic<uint64_t> queued{0}, published{0}, dropped{0}, clocks{0};
  std::atomic<bool> stop{false};
  std::atomic<int64_t> clock_ns{-1};  // the loop's newest time (-1: none yet)
  int64_t clock_published_ns = -1;    // publisher thread only
  dds_entity_t odom = 0, imu = 0, joints = 0, battery = 0, link = 0, clock = 0, tf = 0, tf_static = 0;
  RosFrames frames;
  // the frame names of /tf, made once (the messages point into them)
  std::array<FrameTransform, 13> moving;
  std::thread thread;

  void PublishTf(const TelemetrySample& s) {
    geometry_msgs_msg_dds__TransformStamped_ t[13];
    FrameTransform& base = moving[0];
    base.translation[0] = s.x;
    base.translation[1] = s.y;
    base.translation[2] = s.z;
    geometry_msgs_msg_dds__Quaternion_ q;
    Quaternion(s.yaw, s.pitch, s.roll, &q);
    base.rotation[0] = q.x;
    base.rotation[1] = q.y;
    base.rotation[2] = q.z;
    base.rotation[3] = q.w;
    uint32_t n = 1;
    if (frames.wheels) {
      for (int k = 0; k < 6; ++k) {
        AxisAngle(0, 0, 1, s.steer[k], moving[1 + 2 * k].rotation);
        AxisAngle(0, 1, 0, s.wheel_angle[k], moving[2 + 2 * k].rotation);
      }
      n = 13;
    }
    for (uint32_t k = 0; k < n; ++k) t[k] = ToTransformStamped(moving[k], s.stamp_s);
    tf2_msgs_msg_dds__TFMessage_ m{};
    m.transforms = {n, n, t, false};
    dds_write(tf, &m);
  }

  void Publish(const TelemetrySample& s) {
    const auto on = [&s](TelemetryTopic t) { return (s.topics >> t) & 1u; };
    if (on(kOdom)) PublishTf(s);
    if (on(kOdom)) {
      nav_msgs_msg_dds__Odometry_ o{};
      Stamp(&o.header.stamp, s.stamp_s);
      o.header.frame_id = const_cast<char*>("odom");
      o.child_frame_id = const_cast<char*>("base_link");
      o.pose.pose.position = {s.x, s.y, s.z};
      Quaternion(s.yaw, s.pitch, s.roll, &o.pose.pose.orientation);
      // ROS: the twist is in the child (body) frame
      const double c = std::cos(s.yaw), sn = std::sin(s.yaw);
      o.twist.twist.linear = {c * s.vx + sn * s.vy, -sn * s.vx + c * s.vy, s.vz};
      o.twist.twist.angular = {s.wx, s.wy, s.wz};
      dds_write(odom, &o);
    }
    if (on(kImu)) {
      sensor_msgs_msg_dds__Imu_ m{};
      Stamp(&m.header.stamp, s.stamp_s);
      m.header.frame_id = const_cast<char*>("imu_link");
      Quaternion(s.yaw, s.pitch, s.roll, &m.orientation);
      m.angular_velocity = {s.gyro[0], s.gyro[1], s.gyro[2]};
      m.linear_acceleration = {s.accel[0], s.accel[1], s.accel[2]};
      dds_write(imu, &m);
    }
    if (on(kJointStates)) {
      static char* kNames[18] = {
          const_cast<char*>("steer_fl"), const_cast<char*>("steer_fr"), const_cast<char*>("steer_ml"),
          const_cast<char*>("steer_mr"), const_cast<char*>("steer_rl"), const_cast<char*>("steer_rr"),
          const_cast<char*>("wheel_fl"), const_cast<char*>("wheel_fr"), const_cast<char*>("wheel_ml"),
          const_cast<char*>("wheel_mr"), const_cast<char*>("wheel_rl"), const_cast<char*>("wheel_rr")};
      double pos[12], vel[12];
      for (int k = 0; k < 6; ++k) {
        pos[k] = s.steer[k];
        vel[k] = 0;
        pos[6 + k] = s.wheel_angle[k];
        vel[6 + k] = s.wheel_speed[k];
      }
      sensor_msgs_msg_dds__JointState_ j{};
      Stamp(&j.header.stamp, s.stamp_s);
      j.header.frame_id = const_cast<char*>("");
      j.name = {12, 12, kNames, false};
      j.position = {12, 12, pos, false};
      j.velocity = {12, 12, vel, false};
      dds_write(joints, &j);
    }
    if (s.battery && on(kBattery)) {
      sensor_msgs_msg_dds__BatteryState_ b{};
      Stamp(&b.header.stamp, s.stamp_s);
      b.header.frame_id = const_cast<char*>("");
      b.voltage = static_cast<float>(s.battery_voltage);
      b.current = static_cast<float>(s.battery_current);
      b.percentage = static_cast<float>(s.battery_soc);
      b.temperature = b.charge = b.capacity = b.design_capacity = std::nanf("");
      b.present = true;
      b.location = const_cast<char*>("");
      b.serial_number = const_cast<char*>("");
      dds_write(battery, &b);
    }
    if (on(kLinkStatus)) {
      selene_msgs_msg_dds__LinkStatus_ l{};
      Stamp(&l.header.stamp, s.stamp_s);
      l.header.frame_id = const_cast<char*>("");
      l.command_fresh = s.command_fresh;
      l.command_age_s = s.command_age_s;
      l.commands_received = s.commands_received;
      l.commands_rejected = s.commands_rejected;
      l.telemetry_dropped = dropped.load();
      dds_write(link, &l);
    }
    ++published;
  }

  // The newest simulated time, once: true when there was one to write.
  bool PublishClock() {
    const int64_t ns = clock_ns.load(std::memory_order_acquire);
    if (ns < 0 || ns == clock_published_ns) return false;
    clock_published_ns = ns;
    rosgraph_msgs_msg_dds__Clock_ c{};
    c.clock.sec = static_cast<int32_t>(ns / 1000000000);
    c.clock.nanosec = static_cast<uint32_t>(ns % 1000000000);
    dds_write(clock, &c);
    ++clocks;
    return true;
  }

  void Run() {
    TelemetrySample s;
    while (!stop.load(std::memory_order_acquire)) {
      bool any = PublishClock();
      while (queue.TryPop(&s)) {
        PublishClock();  // time first: a use_sim_time node sees the time of what follows
        Publish(s);
        any = true;
      }
      if (!any) std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
    PublishClock();
    while (queue.TryPop(&s)) Publish(s);
  }
};

DdsTelemetrySink::DdsTelemetrySink(DdsParticipant& p, size_t capacity, const RosFrames& frames, Delivery delivery)
    : impl_(std::make_unique<Impl>(delivery == Delivery::kCaller ? 1 : capacity)) {
  Impl& m = *impl_;
  m.on_caller = delivery == Delivery::kCaller;
  m.participant = p.handle();
  const std::string& ns = p.config().ns;
  dds_qos_t* q = RosQos();
  const auto writer = [&](const dds_topic_descriptor_t* desc, const std::string& name) {
    const dds_entity_t w = dds_create_writer(p.handle(), MakeTopic(p.handle(), desc, RosTopic(ns, name)), q, nullptr);
    SELENE_THROW_UNLESS(w > 0, "DDS writer on '{}': {}", RosTopic(ns, name), DdsError(w));
    return w;
  };
  m.odom = writer(&nav_msgs_msg_dds__Odometry__desc, "odom");
  m.imu = writer(&sensor_msgs_msg_dds__Imu__desc, "imu");
  m.joints = writer(&sensor_msgs_msg_dds__JointState__desc, "joint_states");
  m.battery = writer(&sensor_msgs_msg_dds__BatteryState__desc, "battery_state");
  m.link = writer(&selene_msgs_msg_dds__LinkStatus__desc, "selene/link_status");
  dds_delete_qos(q);
  // the global topics: no namespace, as tf2 and rclcpp name them
  const auto global = [&](const dds_topic_descriptor_t* desc, const std::string& name, dds_qos_t* qos) {
    const dds_entity_t w = dds_create_writer(p.handle(), MakeTopic(p.handle(), desc, RosTopic("", name)), qos, nullptr);
    dds_delete_qos(qos);
    SELENE_THROW_UNLESS(w > 0, "DDS writer on '{}': {}", RosTopic("", name), DdsError(w));
    return w;
  };
  m.clock = global(&rosgraph_msgs_msg_dds__Clock__desc, "clock", ClockQos());
  m.tf = global(&tf2_msgs_msg_dds__TFMessage__desc, "tf", TfQos());
  m.tf_static = global(&tf2_msgs_msg_dds__TFMessage__desc, "tf_static", LatchedQos());
  for (const dds_entity_t w : {m.odom, m.imu, m.joints, m.battery, m.link, m.clock, m.tf, m.tf_static})
    p.AddToNode(w, /*is_reader=*/false);
  m.frames = frames;
  m.moving[0] = {"odom", "base_link"};
  for (int k = 0; k < 6; ++k) {
    const std::string steer = fmt::format("steer_{}_link", kWheelNames[k]);
    m.moving[1 + 2 * k] = {"base_link", steer};
    for (int i = 0; i < 3; ++i) m.moving[1 + 2 * k].translation[i] = frames.hub[k][i];
    m.moving[2 + 2 * k] = {steer, fmt::format("wheel_{}_link", kWheelNames[k])};
  }
  // /tf_static once, stamped at the start of the run: transient local keeps
  // it for every subscriber that comes later
  const std::vector<FrameTransform> fixed = StaticTransforms(frames);
  std::vector<geometry_msgs_msg_dds__TransformStamped_> st;
  for (const FrameTransform& f : fixed) st.push_back(ToTransformStamped(f, 0.0));
  tf2_msgs_msg_dds__TFMessage_ sm{};
  sm.transforms = {static_cast<uint32_t>(st.size()), static_cast<uint32_t>(st.size()), st.data(), false};
  const dds_return_t rc = dds_write(m.tf_static, &sm);
  SELENE_THROW_UNLESS(rc == DDS_RETCODE_OK, "DDS write on 'rt/tf_static': {}", DdsError(rc));
  if (!m.on_caller) m.thread = std::thread([&m] { m.Run(); });
}

DdsTelemetrySink::~DdsTelemetrySink() {
  impl_->stop.store(true, std::memory_order_release);
  if (impl_->thread.joinable()) impl_->thread.join();
}

bool DdsTelemetrySink::Push(const TelemetrySample& s) {
  if (impl_->on_caller) {
    ++impl_->queued;
    impl_->Publish(s);
    return true;
  }
  if (!impl_->queue.TryPush(s)) {
    ++impl_->dropped;
    return false;
  }
  ++impl_->queued;
  return true;
}

TelemetryStats DdsTelemetrySink::stats() const {
  return {impl_->queued.load(), impl_->published.load(), impl_->dropped.load(), impl_->clocks.load()};
}

void DdsTelemetrySink::SetClock(double stamp_s) {
  impl_->clock_ns.store(std::llround(stamp_s * 1e9), std::memory_order_release);
  if (impl_->on_caller) impl_->PublishClock();
}

uint32_t DdsTelemetrySink::remote_odometry_readers() const {
  dds_instance_handle_t handles[64];
  const dds_return_t n = dds_get_matched_subscriptions(impl_->odom, handles, 64);
  if (n <= 0) return 0;
  dds_guid_t own;
  if (dds_get_guid(impl_->participant, &own) != DDS_RETCODE_OK) return 0;
  uint32_t remote = 0;
  for (int k = 0; k < std::min<int>(n, 64); ++k) {
    dds_builtintopic_endpoint_t* e = dds_get_matched_subscription_data(impl_->odom, handles[k]);
    if (e == nullptr) continue;
    // a GUID's first 12 bytes are its participant's prefix
    if (std::memcmp(e->participant_key.v, own.v, 12) != 0) ++remote;
    dds_builtintopic_free_endpoint(e);
  }
  return remote;
}

// ---- camera ------------------------------------------------------------------

struct DdsCameraSink::Impl {
  struct Image {
    double stamp_s = 0;
    std::string format;
    std::vector<uint8_t> data;
  };
  explicit Impl(size_t capacity) : queue(capacity) {}
  SpscQueue<Image> queue;
  std::atomic<uint64_t> queued{0}, published{0}, dropped{0};
  std::atomic<bool> stop{false};
  CameraModel model;
  std::string frame_id;
  dds_entity_t image = 0, info = 0;
  std::thread thread;

  void Publish(Image& im) {
    sensor_msgs_msg_dds__CompressedImage_ c{};
    Stamp(&c.header.stamp, im.stamp_s);
    c.header.frame_id = frame_id.data();
    c.format = im.format.data();
    c.data = {static_cast<uint32_t>(im.data.size()), static_cast<uint32_t>(im.data.size()), im.data.data(), false};
    dds_write(image, &c);
    // the pinhole: K, no distortion (plumb_bob with zero coefficients), R
    // the identity (a monocular camera), P = [K | 0]
    sensor_msgs_msg_dds__CameraInfo_ ci{};
    ci.header = c.header;
    ci.width = static_cast<uint32_t>(model.width);
    ci.height = static_cast<uint32_t>(model.height);
    ci.distortion_model = const_cast<char*>("plumb_bob");
    double d[5] = {0, 0, 0, 0, 0};
    ci.d = {5, 5, d, false};
    const double k[9] = {model.fx, 0, model.cx, 0, model.fy, model.cy, 0, 0, 1};
    std::copy(k, k + 9, ci.k);
    const double r[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    std::copy(r, r + 9, ci.r);
    const double pm[12] = {model.fx, 0, model.cx, 0, 0, model.fy, model.cy, 0, 0, 0, 1, 0};
    std::copy(pm, pm + 12, ci.p);
    ci.roi.width = ci.roi.height = 0;  // the whole image
    dds_write(info, &ci);
    ++published;
  }

  void Run() {
    Image im;
    while (!stop.load(std::memory_order_acquire)) {
      bool any = false;
      while (queue.TryPop(&im)) {
        Publish(im);
        any = true;
      }
      if (!any) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    while (queue.TryPop(&im)) Publish(im);
  }
};

DdsCameraSink::DdsCameraSink(DdsParticipant& p, const CameraModel& model, size_t capacity)
    : impl_(std::make_unique<Impl>(capacity)) {
  SELENE_THROW_UNLESS(model.width > 0 && model.height > 0 && model.fx > 0 && model.fy > 0,
                      "camera '{}': {}x{} pixels with focal lengths {}, {}: all must be > 0", model.name, model.width,
                      model.height, model.fx, model.fy);
  SELENE_THROW_UNLESS(!model.name.empty() && model.name.front() != '/' && model.name.back() != '/',
                      "camera name '{}': not empty, no slash at either end", model.name);
  Impl& m = *impl_;
  m.model = model;
  m.frame_id = model.name + "_optical_frame";
  const std::string& ns = p.config().ns;
  dds_qos_t* q = RosQos();
  const auto writer = [&](const dds_topic_descriptor_t* desc, const std::string& name) {
    const dds_entity_t w = dds_create_writer(p.handle(), MakeTopic(p.handle(), desc, RosTopic(ns, name)), q, nullptr);
    SELENE_THROW_UNLESS(w > 0, "DDS writer on '{}': {}", RosTopic(ns, name), DdsError(w));
    p.AddToNode(w, /*is_reader=*/false);
    return w;
  };
  m.image = writer(&sensor_msgs_msg_dds__CompressedImage__desc, model.name + "/image_raw/compressed");
  m.info = writer(&sensor_msgs_msg_dds__CameraInfo__desc, model.name + "/camera_info");
  dds_delete_qos(q);
  m.thread = std::thread([&m] { m.Run(); });
}

DdsCameraSink::~DdsCameraSink() {
  impl_->stop.store(true, std::memory_order_release);
  impl_->thread.join();
}

bool DdsCameraSink::Push(double stamp_s, const std::string& format, const std::vector<uint8_t>& data) {
  if (!impl_->queue.TryPush({stamp_s, format, data})) {
    ++impl_->dropped;
    return false;
  }
  ++impl_->queued;
  return true;
}

CameraStats DdsCameraSink::stats() const {
  return {impl_->queued.load(), impl_->published.load(), impl_->dropped.load()};
}

// ---- recorder --------------------------------------------------------------

struct DdsRecorder::Impl {
  struct Stream {
    Impl* owner = nullptr;
    dds_entity_t reader = 0;
    uint16_t channel = 0;
  };
  McapWriter* writer = nullptr;
  std::mutex mutex;  // listeners of different readers may run at once
  std::vector<std::unique_ptr<Stream>> streams;
  std::vector<dds_listener_t*> listeners;
  std::atomic<uint64_t> recorded{0};

  // On Cyclone's listener thread, for reader rd (s->reader may not be
  // assigned yet: the listener can run before dds_create_reader returns).
  static void OnData(dds_entity_t rd, void* arg) {
    Stream* s = static_cast<Stream*>(arg);
    struct ddsi_serdata* data[16];
    dds_sample_info_t infos[16];
    for (;;) {
      const dds_return_t n = dds_takecdr(rd, data, 16, infos, 0);
      if (n <= 0) break;
      const uint64_t now = static_cast<uint64_t>(
          std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
              .count());
      std::vector<uint8_t> bytes;
      for (int k = 0; k < n; ++k) {
        if (infos[k].valid_data) {
          bytes.resize(ddsi_serdata_size(data[k]));
          ddsi_serdata_to_ser(data[k], 0, bytes.size(), bytes.data());
          const auto published = infos[k].source_timestamp > 0 ? static_cast<uint64_t>(infos[k].source_timestamp) : now;
          std::lock_guard<std::mutex> lock(s->owner->mutex);
          try {
            s->owner->writer->Write(s->channel, now, published, bytes.data(), bytes.size());
            ++s->owner->recorded;
          } catch (const Error&) {
            // a failing disk: the run goes on; the missing count shows it
          }
        }
        ddsi_serdata_unref(data[k]);
      }
    }
  }
};

DdsRecorder::DdsRecorder(DdsParticipant& p, McapWriter* writer, const std::string& cmd_topic,
                         const std::string& camera, bool stamped_commands)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.writer = writer;
  const std::string& ns = p.config().ns;
  // QoS a reader needs to match the writer: best effort takes either; a
  // transient-local one also gets what was written before it joined
  enum Qos { kReliable, kBestEffort, kLatched };
  struct Entry {
    const dds_topic_descriptor_t* desc;
    std::string topic, type, schema;
    Qos qos = kReliable;
  };
  const bool humble = p.config().ros_distro == RosDistro::kHumble;
  std::vector<Entry> entries = {
      stamped_commands ? Entry{&geometry_msgs_msg_dds__TwistStamped__desc, cmd_topic, "geometry_msgs/msg/TwistStamped",
                               schemas::kTwistStamped}
                       : Entry{&geometry_msgs_msg_dds__Twist__desc, cmd_topic, "geometry_msgs/msg/Twist", schemas::kTwist},
      {&nav_msgs_msg_dds__Odometry__desc, RosTopic(ns, "odom"), "nav_msgs/msg/Odometry", schemas::kOdometry},
      {&sensor_msgs_msg_dds__Imu__desc, RosTopic(ns, "imu"), "sensor_msgs/msg/Imu", schemas::kImu},
      {&sensor_msgs_msg_dds__JointState__desc, RosTopic(ns, "joint_states"), "sensor_msgs/msg/JointState",
       schemas::kJointState},
      {&sensor_msgs_msg_dds__BatteryState__desc, RosTopic(ns, "battery_state"), "sensor_msgs/msg/BatteryState",
       schemas::kBatteryState},
      {&selene_msgs_msg_dds__LinkStatus__desc, RosTopic(ns, "selene/link_status"), "selene_msgs/msg/LinkStatus",
       schemas::kLinkStatus},
      {&rosgraph_msgs_msg_dds__Clock__desc, RosTopic("", "clock"), "rosgraph_msgs/msg/Clock", schemas::kClock,
       kBestEffort},
      {&tf2_msgs_msg_dds__TFMessage__desc, RosTopic("", "tf"), "tf2_msgs/msg/TFMessage", schemas::kTFMessage},
      {&tf2_msgs_msg_dds__TFMessage__desc, RosTopic("", "tf_static"), "tf2_msgs/msg/TFMessage", schemas::kTFMessage,
       kLatched},
      // the graph: "ros_discovery_info" has no rt/ prefix and keeps its name
      {humble ? &rmw_dds_common_msg_dds__ParticipantEntitiesInfo__desc : JazzyGraphDescriptor(), "ros_discovery_info",
       "rmw_dds_common/msg/ParticipantEntitiesInfo",
       humble ? schemas::kParticipantEntitiesInfoHumble : schemas::kParticipantEntitiesInfoJazzy, kLatched},
  };
  if (!camera.empty()) {
    entries.push_back({&sensor_msgs_msg_dds__CompressedImage__desc, RosTopic(ns, camera + "/image_raw/compressed"),
                       "sensor_msgs/msg/CompressedImage", schemas::kCompressedImage});
    entries.push_back({&sensor_msgs_msg_dds__CameraInfo__desc, RosTopic(ns, camera + "/camera_info"),
                       "sensor_msgs/msg/CameraInfo", schemas::kCameraInfo});
  }
  for (const Entry& e : entries) {
    dds_qos_t* q = dds_create_qos();
    dds_qset_reliability(q, e.qos == kBestEffort ? DDS_RELIABILITY_BEST_EFFORT : DDS_RELIABILITY_RELIABLE,
                         DDS_MSECS(100));
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 100);
    if (e.qos == kLatched) dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
    auto s = std::make_unique<Impl::Stream>();
    s->owner = &m;
    const uint16_t schema = writer->AddSchema(e.type, "ros2msg", e.schema);
    // ROS 2 names the topic without the rt/ prefix, with a leading slash
    const std::string ros_topic = e.topic.rfind("rt/", 0) == 0 ? e.topic.substr(2) : "/" + e.topic;  // "rt/x" -> "/x"
    s->channel = writer->AddChannel(schema, ros_topic, "cdr", {{"dds_topic", e.topic}});
    dds_listener_t* l = dds_create_listener(s.get());
    dds_lset_data_available(l, &Impl::OnData);
    m.listeners.push_back(l);
    s->reader = dds_create_reader(p.handle(), MakeTopic(p.handle(), e.desc, e.topic), q, l);
    dds_delete_qos(q);
    SELENE_THROW_UNLESS(s->reader > 0, "DDS recorder reader on '{}': {}", e.topic, DdsError(s->reader));
    m.streams.push_back(std::move(s));
  }
}

DdsRecorder::~DdsRecorder() {
  for (auto& s : impl_->streams) dds_delete(s->reader);
  for (dds_listener_t* l : impl_->listeners) dds_delete_listener(l);
}

uint64_t DdsRecorder::recorded() const { return impl_->recorded.load(); }

}  // namespace selene::io
