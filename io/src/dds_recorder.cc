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

// The recorder: every topic of the run into MCAP.
namespace selene::io {

using namespace dds_internal;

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
