// The DDS transport against a plain Cyclone DDS peer in the same process
// (its own participant, as a ROS 2 node would have): commands in with the
// ROS 2 names, types and QoS, telemetry out. Every participant is pinned to
// loopback by the shipped configuration; each test process takes its own
// domain id and namespace so that parallel tests never hear each other.
#include "selene/io/dds.h"
#include "dds_test_peer.h"
#include "selene/io/io_params.h"
#include "selene/runtime/config.h"

#include <dds/dds.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <thread>

#include <gtest/gtest.h>

#include "ros2.h"
#include "selene.h"
#include "selene/runtime/check.h"

namespace selene::io {
namespace {

DdsConfig TestConfig(const std::string& name) { return selene_test::DdsTestConfig("test", name); }
using selene_test::WaitFor;

// A ROS 2-like publisher of geometry_msgs/Twist.
struct TwistPeer {
  explicit TwistPeer(DdsParticipant& p, const std::string& topic) {
    t = dds_create_topic(p.handle(), &geometry_msgs_msg_dds__Twist__desc, topic.c_str(), nullptr, nullptr);
    dds_qos_t* q = dds_create_qos();
    dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 10);
    w = dds_create_writer(p.handle(), t, q, nullptr);
    dds_delete_qos(q);
  }
  bool Matched() const {
    dds_publication_matched_status_t s;
    return dds_get_publication_matched_status(w, &s) == 0 && s.current_count > 0;
  }
  void Send(double vx, double wz, double vy = 0) {
    geometry_msgs_msg_dds__Twist_ m{};
    m.linear.x = vx;
    m.linear.y = vy;
    m.angular.z = wz;
    dds_write(w, &m);
  }
  dds_entity_t t = 0, w = 0;
};

TEST(Dds, TopicNamesFollowRos2) {
  EXPECT_EQ(RosTopic("", "cmd_vel"), "rt/cmd_vel");
  EXPECT_EQ(RosTopic("rover1", "cmd_vel"), "rt/rover1/cmd_vel");
  DdsConfig bad;
  bad.ns = "/rover1";
  EXPECT_THROW(DdsParticipant{bad}, Error);
  bad = {};
  bad.config_file = "/nonexistent/cyclone.xml";
  try {
    DdsParticipant p(bad);
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/cyclone.xml: Cyclone DDS configuration not found");
  }
}

TEST(Dds, CommandsArriveAreLatchedAndTheWatchdogStops) {
  const DdsConfig c = TestConfig("cmd");
  DdsParticipant sim(c), peer_participant(c);
  const std::string topic = RosTopic(c.ns, "cmd_vel");
  DdsCommandSource source(sim, topic, {}, 0.25);
  TwistPeer peer(peer_participant, topic);
  ASSERT_TRUE(WaitFor([&] { return peer.Matched(); }));
  // nothing yet: stand still
  LatchedCommand l = source.Latch(CommandClockSeconds());
  EXPECT_FALSE(l.fresh);
  EXPECT_EQ(l.v, 0.0);
  peer.Send(0.8, 0.1);
  ASSERT_TRUE(WaitFor([&] { return source.stats().received == 1; }));
  l = source.Latch(CommandClockSeconds());
  EXPECT_TRUE(l.fresh);
  EXPECT_DOUBLE_EQ(l.v, 0.8);
  EXPECT_DOUBLE_EQ(l.w, 0.1);
  EXPECT_LT(l.age_s, 0.25);
  // the newest wins
  peer.Send(1.2, -0.2);
  ASSERT_TRUE(WaitFor([&] { return source.stats().received == 2; }));
  l = source.Latch(CommandClockSeconds());
  EXPECT_DOUBLE_EQ(l.v, 1.2);
  // silence past the watchdog: a controlled stop, counted once
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  l = source.Latch(CommandClockSeconds());
  EXPECT_FALSE(l.fresh);
  EXPECT_EQ(l.v, 0.0);
  EXPECT_EQ(l.w, 0.0);
  EXPECT_GT(l.age_s, 0.25);
  source.Latch(CommandClockSeconds());
  EXPECT_EQ(source.stats().watchdog_stops, 1u);
}

TEST(Dds, BadCommandsAreRejectedAndCounted) {
  const DdsConfig c = TestConfig("bad");
  DdsParticipant sim(c), peer_participant(c);
  const std::string topic = RosTopic(c.ns, "cmd_vel");
  DdsCommandSource source(sim, topic, {2.0, 0.5}, 0.25);
  TwistPeer peer(peer_participant, topic);
  ASSERT_TRUE(WaitFor([&] { return peer.Matched(); }));
  peer.Send(0.5, 0.0);
  peer.Send(std::numeric_limits<double>::quiet_NaN(), 0.0);
  peer.Send(0.5, std::numeric_limits<double>::infinity());
  peer.Send(5.0, 0.0);   // beyond 2 m/s
  peer.Send(0.5, 0.0, -3.0);  // sideways beyond 2 m/s
  ASSERT_TRUE(WaitFor([&] { return source.stats().received == 5; }));
  EXPECT_EQ(source.stats().rejected, 4u);
  EXPECT_EQ(source.last_rejection(), "linear.y = -3 m/s beyond +-2");
  const LatchedCommand l = source.Latch(CommandClockSeconds());
  EXPECT_TRUE(l.fresh);
  EXPECT_DOUBLE_EQ(l.v, 0.5);  // the last valid one stands
}

// The listener's check, on its own (the DDS command fuzz target's subject).
TEST(Dds, TwistRejectionNamesTheFirstBadValue) {
  const CommandLimits lim{2.0, 0.5};
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(TwistRejection({0.5, 0, 0, 0, 0, 0.1}, lim), "");
  EXPECT_EQ(TwistRejection({0.5, 0, 9, 9, 9, 0.1}, lim), "");  // unused axes: finite is enough
  EXPECT_EQ(TwistRejection({0, 0, nan, 0, 0, 0}, lim), "linear.z = nan");
  EXPECT_EQ(TwistRejection({0, 0, 0, 0, 0, -inf}, lim), "angular.z = -inf");
  EXPECT_EQ(TwistRejection({-2.5, 0, 0, 0, 0, 0}, lim), "linear.x = -2.5 m/s beyond +-2");
  EXPECT_EQ(TwistRejection({0, 0, 0, 0, 0, 0.75}, lim), "angular.z = 0.75 rad/s beyond +-0.5");
}

// The rules CAN commands obey apply to DDS commands too: here a speed step
// beyond the acceleration limit (period and jerk rules opened wide, so that
// the test's own send timing cannot trip them).
TEST(Dds, CommandsAreCheckedAgainstTheSharedRules) {
  const DdsConfig c = TestConfig("rules");
  DdsParticipant sim(c), peer_participant(c);
  const std::string topic = RosTopic(c.ns, "cmd_vel");
  ValidationRules rules;
  rules.period_jitter_s = 10;
  rules.max_jerk_m_s3 = 1e9;
  rules.max_age_s = 5;
  // a watchdog of 2 s: the last command must still be fresh at the end on
  // a loaded machine or under ThreadSanitizer (the watchdog has its own test)
  DdsCommandSource source(sim, topic, {}, 2.0, &rules);
  TwistPeer peer(peer_participant, topic);
  ASSERT_TRUE(WaitFor([&] { return peer.Matched(); }));
  for (const double v : {0.0, 0.01, 0.02, 2.0, 2.0}) {
    peer.Send(v, 0.0);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_TRUE(WaitFor([&] { return source.stats().received == 5; }));
  const ValidationReport r = source.validation();
  EXPECT_EQ(r.frames, 5u);
  EXPECT_EQ(r.counts[static_cast<int>(ValidationRule::kAcceleration)], 1u);
  EXPECT_EQ(r.violations, 1u);
  ASSERT_EQ(r.kept.size(), 1u);
  EXPECT_EQ(r.kept[0].rule, ValidationRule::kAcceleration);
  EXPECT_DOUBLE_EQ(source.Latch(CommandClockSeconds()).v, 2.0);  // flagged, still applied
}

TEST(Dds, TelemetryIsPublishedAndAFullQueueDropsAndCounts) {
  const DdsConfig c = TestConfig("tel");
  DdsParticipant sim(c), peer_participant(c);
  const dds_entity_t topic = dds_create_topic(peer_participant.handle(), &nav_msgs_msg_dds__Odometry__desc,
                                              RosTopic(c.ns, "odom").c_str(), nullptr, nullptr);
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
  const dds_entity_t reader = dds_create_reader(peer_participant.handle(), topic, q, nullptr);
  dds_delete_qos(q);
  {
    DdsTelemetrySink sink(sim, 4);
    ASSERT_TRUE(WaitFor([&] {
      dds_subscription_matched_status_t s;
      return dds_get_subscription_matched_status(reader, &s) == 0 && s.current_count > 0;
    }));
    TelemetrySample s;
    s.stamp_s = 12.25;
    s.x = 3;
    s.y = -4;
    s.z = 1.5;
    s.yaw = std::acos(-1.0) / 2;  // facing north
    s.vy = 2;                     // moving north: forward in the body frame
    ASSERT_TRUE(sink.Push(s));
    ASSERT_TRUE(WaitFor([&] { return sink.stats().published == 1; }));
    // a burst the publisher cannot keep up with: some are dropped, none lost
    // silently
    int accepted = 0;
    for (int k = 0; k < 200; ++k) accepted += sink.Push(s);
    const TelemetryStats st = sink.stats();
    EXPECT_EQ(st.queued, 1u + accepted);
    EXPECT_EQ(st.dropped, 200u - accepted);
    EXPECT_GT(st.dropped, 0u);
  }
  void* samples[1] = {nullptr};
  dds_sample_info_t info;
  ASSERT_TRUE(WaitFor([&] { return dds_take(reader, samples, &info, 1, 1) > 0; }));
  const auto* o = static_cast<const nav_msgs_msg_dds__Odometry_*>(samples[0]);
  EXPECT_EQ(o->header.stamp.sec, 12);
  EXPECT_EQ(o->header.stamp.nanosec, 250000000u);
  EXPECT_STREQ(o->header.frame_id, "odom");  // REP-105
  EXPECT_STREQ(o->child_frame_id, "base_link");
  EXPECT_DOUBLE_EQ(o->pose.pose.position.x, 3);
  EXPECT_DOUBLE_EQ(o->pose.pose.position.y, -4);
  EXPECT_NEAR(o->pose.pose.orientation.z, std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(o->pose.pose.orientation.w, std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(o->twist.twist.linear.x, 2, 1e-12);  // body frame
  EXPECT_NEAR(o->twist.twist.linear.y, 0, 1e-12);
  dds_return_loan(reader, samples, 1);
}

// A lockstep controller's commands: every TwistStamped in the order it
// came, its stamp as sent (what it means is the session's), and a wait that
// ends empty when none comes.
TEST(Dds, StampedCommandsComeInArrivalOrderAsSent) {
  const DdsConfig c = TestConfig("stamped");
  DdsParticipant sim(c), peer(c);
  const std::string topic = RosTopic(c.ns, "cmd_vel");
  DdsStampedCommandReader reader(sim, topic);
  EXPECT_EQ(reader.writers(), 0u);
  StampedTwist got;
  EXPECT_FALSE(reader.Next(0.01, &got));
  const dds_entity_t t =
      dds_create_topic(peer.handle(), &geometry_msgs_msg_dds__TwistStamped__desc, topic.c_str(), nullptr, nullptr);
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 10);
  const dds_entity_t w = dds_create_writer(peer.handle(), t, q, nullptr);
  dds_delete_qos(q);
  ASSERT_TRUE(WaitFor([&] { return reader.writers() == 1; }));
  ASSERT_TRUE(WaitFor([&] {
    dds_publication_matched_status_t st;
    return dds_get_publication_matched_status(w, &st) == 0 && st.current_count > 0;
  }));
  const std::array<std::pair<int32_t, uint32_t>, 3> stamps = {{{0, 30000000}, {0, 10000000}, {-1, 1500000000}}};
  for (size_t k = 0; k < stamps.size(); ++k) {
    geometry_msgs_msg_dds__TwistStamped_ m{};
    m.header.stamp.sec = stamps[k].first;
    m.header.stamp.nanosec = stamps[k].second;
    m.header.frame_id = const_cast<char*>("base_link");
    m.twist.linear.x = 0.5 + static_cast<double>(k);
    m.twist.angular.z = -0.25;
    ASSERT_EQ(dds_write(w, &m), DDS_RETCODE_OK);
  }
  for (size_t k = 0; k < stamps.size(); ++k) {
    ASSERT_TRUE(reader.Next(5, &got)) << k;
    EXPECT_EQ(got.sec, stamps[k].first);
    EXPECT_EQ(got.nanosec, stamps[k].second);
    EXPECT_EQ(got.twist[0], 0.5 + static_cast<double>(k));
    EXPECT_EQ(got.twist[5], -0.25);
  }
  EXPECT_FALSE(reader.Next(0.01, &got));
  EXPECT_EQ(reader.received(), 3u);
  EXPECT_EQ(reader.dropped(), 0u);
}

// Lockstep's telemetry: written by the caller, so on the wire when Push
// returns; and the odometry readers that count are those of other
// participants, not a recorder of Selene's own.
TEST(Dds, TelemetryWrittenByTheCallerAndRemoteOdometryReaders) {
  const DdsConfig c = TestConfig("caller");
  DdsParticipant sim(c), peer(c);
  DdsTelemetrySink sink(sim, 64, {}, DdsTelemetrySink::Delivery::kCaller);
  EXPECT_EQ(sink.remote_odometry_readers(), 0u);
  const dds_entity_t own_topic = dds_create_topic(sim.handle(), &nav_msgs_msg_dds__Odometry__desc,
                                                  RosTopic(c.ns, "odom").c_str(), nullptr, nullptr);
  const dds_entity_t own = selene_test::CreatePeerReader(sim.handle(), own_topic, true, false);
  const dds_entity_t topic = dds_create_topic(peer.handle(), &nav_msgs_msg_dds__Odometry__desc,
                                              RosTopic(c.ns, "odom").c_str(), nullptr, nullptr);
  const dds_entity_t reader = selene_test::CreatePeerReader(peer.handle(), topic, true, false);
  ASSERT_TRUE(WaitFor([&] { return sink.remote_odometry_readers() == 1; }));
  ASSERT_TRUE(WaitFor([&] {
    dds_subscription_matched_status_t m;
    return dds_get_subscription_matched_status(own, &m) == 0 && m.current_count > 0;
  }));
  EXPECT_EQ(sink.remote_odometry_readers(), 1u);  // Selene's own reader matched too, and is not counted
  TelemetrySample s;
  s.topics = 1u << kOdom;
  s.stamp_s = 0.37;
  s.x = 2;
  ASSERT_TRUE(sink.Push(s));
  EXPECT_EQ(sink.stats().published, 1u);  // at once: no publisher thread
  void* samples[1] = {nullptr};
  dds_sample_info_t info;
  ASSERT_TRUE(WaitFor([&] { return dds_take(reader, samples, &info, 1, 1) > 0; }));
  const auto* o = static_cast<const nav_msgs_msg_dds__Odometry_*>(samples[0]);
  EXPECT_EQ(o->header.stamp.sec, 0);
  EXPECT_EQ(o->header.stamp.nanosec, 370000000u);
  EXPECT_EQ(o->pose.pose.position.x, 2);
  dds_return_loan(reader, samples, 1);
}

}  // namespace
}  // namespace selene::io

namespace selene::io {
namespace {

// A plain reader on another participant, as a ROS 2 node would subscribe.
struct PeerReader {
  PeerReader(DdsParticipant& p, const dds_topic_descriptor_t* desc, const std::string& topic, bool reliable,
             bool transient_local) {
    t = dds_create_topic(p.handle(), desc, topic.c_str(), nullptr, nullptr);
    r = selene_test::CreatePeerReader(p.handle(), t, reliable, transient_local);
  }
  bool Matched() const {
    dds_subscription_matched_status_t s;
    return dds_get_subscription_matched_status(r, &s) == 0 && s.current_count > 0;
  }
  dds_entity_t t = 0, r = 0;
};

// v rotated by the unit quaternion q (x, y, z, w): the test's own algebra
// (v' = v + 2w (u x v) + 2 u x (u x v)).
std::array<double, 3> Rotate(const double q[4], std::array<double, 3> v) {
  const double ux = q[0], uy = q[1], uz = q[2], w = q[3];
  const double cx = uy * v[2] - uz * v[1], cy = uz * v[0] - ux * v[2], cz = ux * v[1] - uy * v[0];
  const double dx = uy * cz - uz * cy, dy = uz * cx - ux * cz, dz = ux * cy - uy * cx;
  return {v[0] + 2 * (w * cx + dx), v[1] + 2 * (w * cy + dy), v[2] + 2 * (w * cz + dz)};
}

void ExpectNear(const std::array<double, 3>& a, const std::array<double, 3>& b, const std::string& what) {
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(a[k], b[k], 1e-12) << what << " [" << k << "]";
}

TEST(Dds, ClockFollowsTheSimulatedTimeBestEffort) {
  const DdsConfig c = TestConfig("clock");
  DdsParticipant sim(c), peer(c);
  // /clock is global: no namespace
  PeerReader clock(peer, &rosgraph_msgs_msg_dds__Clock__desc, "rt/clock", false, false);
  // a reliable reader asks more than a best-effort writer offers: not matched
  PeerReader reliable(peer, &rosgraph_msgs_msg_dds__Clock__desc, "rt/clock", true, false);
  DdsTelemetrySink sink(sim);
  ASSERT_TRUE(WaitFor([&] { return clock.Matched(); }));
  for (int k = 1; k <= 3; ++k) {
    sink.SetClock(100 + 0.01 * k);
    ASSERT_TRUE(WaitFor([&] { return sink.stats().clock_published == static_cast<uint64_t>(k); }));
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  // the same time again is not a new one; the clock takes no telemetry queue room
  sink.SetClock(100.03);
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_EQ(sink.stats().clock_published, 3u);
  EXPECT_EQ(sink.stats().queued, 0u);
  void* samples[8] = {nullptr};
  dds_sample_info_t info[8];
  int n = 0;
  ASSERT_TRUE(WaitFor([&] {
    n = dds_read(clock.r, samples, info, 8, 8);
    if (n > 0 && n < 3) dds_return_loan(clock.r, samples, n);
    return n == 3;
  }));
  const auto* last = static_cast<const rosgraph_msgs_msg_dds__Clock_*>(samples[2]);
  EXPECT_EQ(last->clock.sec, 100);
  EXPECT_EQ(last->clock.nanosec, 30000000u);
  dds_return_loan(clock.r, samples, n);
  EXPECT_FALSE(reliable.Matched());
}

RosFrames TestFrames() {
  RosFrames f;
  f.wheels = true;
  for (int k = 0; k < 6; ++k) f.hub[k] = {1.0 - (k / 2), k % 2 == 0 ? 0.8 : -0.8, -0.3};
  f.camera = true;
  f.camera_position[0] = 1.2;
  f.camera_position[2] = 1.6;
  f.pan_rad = 0.3;
  f.tilt_rad = -0.35;
  return f;
}

TEST(Dds, TfCarriesTheChassisPoseAndTheWheels) {
  const DdsConfig c = TestConfig("tf");
  DdsParticipant sim(c), peer(c);
  PeerReader tf(peer, &tf2_msgs_msg_dds__TFMessage__desc, "rt/tf", true, false);
  DdsTelemetrySink sink(sim, 64, TestFrames());
  ASSERT_TRUE(WaitFor([&] { return tf.Matched(); }));
  TelemetrySample s;
  s.topics = 1u << kOdom;
  s.stamp_s = 2.5;
  s.x = 10;
  s.y = -3;
  s.z = 0.5;
  s.yaw = 0.4;
  s.steer[0] = 0.3;       // fl steered left
  s.wheel_angle[5] = 2.0;  // rr turned 2 rad
  sink.Push(s);
  void* samples[1] = {nullptr};
  dds_sample_info_t info;
  ASSERT_TRUE(WaitFor([&] { return dds_take(tf.r, samples, &info, 1, 1) > 0; }));
  const auto* m = static_cast<const tf2_msgs_msg_dds__TFMessage_*>(samples[0]);
  ASSERT_EQ(m->transforms._length, 13u);
  const auto& base = m->transforms._buffer[0];
  EXPECT_STREQ(base.header.frame_id, "odom");
  EXPECT_STREQ(base.child_frame_id, "base_link");
  EXPECT_EQ(base.header.stamp.sec, 2);
  EXPECT_EQ(base.header.stamp.nanosec, 500000000u);
  EXPECT_DOUBLE_EQ(base.transform.translation.x, 10);
  EXPECT_DOUBLE_EQ(base.transform.translation.y, -3);
  const double qb[4] = {base.transform.rotation.x, base.transform.rotation.y, base.transform.rotation.z,
                        base.transform.rotation.w};
  ExpectNear(Rotate(qb, {1, 0, 0}), {std::cos(0.4), std::sin(0.4), 0}, "base_link x in odom");
  // base_link -> steer_fl_link at the hub, turned by the steer angle about z
  const auto& steer = m->transforms._buffer[1];
  EXPECT_STREQ(steer.header.frame_id, "base_link");
  EXPECT_STREQ(steer.child_frame_id, "steer_fl_link");
  EXPECT_DOUBLE_EQ(steer.transform.translation.x, 1.0);
  EXPECT_DOUBLE_EQ(steer.transform.translation.y, 0.8);
  EXPECT_DOUBLE_EQ(steer.transform.translation.z, -0.3);
  const double qs[4] = {steer.transform.rotation.x, steer.transform.rotation.y, steer.transform.rotation.z,
                        steer.transform.rotation.w};
  ExpectNear(Rotate(qs, {1, 0, 0}), {std::cos(0.3), std::sin(0.3), 0}, "steer_fl_link x");
  // steer_rr_link -> wheel_rr_link: the spin about the axle (y)
  const auto& wheel = m->transforms._buffer[12];
  EXPECT_STREQ(wheel.header.frame_id, "steer_rr_link");
  EXPECT_STREQ(wheel.child_frame_id, "wheel_rr_link");
  const double qw[4] = {wheel.transform.rotation.x, wheel.transform.rotation.y, wheel.transform.rotation.z,
                        wheel.transform.rotation.w};
  ExpectNear(Rotate(qw, {1, 0, 0}), {std::cos(2.0), 0, -std::sin(2.0)}, "wheel_rr_link x");
  ExpectNear(Rotate(qw, {0, 1, 0}), {0, 1, 0}, "wheel_rr_link axle");
  dds_return_loan(tf.r, samples, 1);
}

// /tf_static is transient local: a subscriber that joins a second after it
// was written still gets it, with the camera's optical frame as REP-103 has
// it (z forward along the view, x right, y down).
TEST(Dds, TfStaticReachesALateJoiner) {
  const DdsConfig c = TestConfig("tfs");
  DdsParticipant sim(c), peer(c);
  DdsTelemetrySink sink(sim, 64, TestFrames());
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  PeerReader late(peer, &tf2_msgs_msg_dds__TFMessage__desc, "rt/tf_static", true, true);
  void* samples[2] = {nullptr};
  dds_sample_info_t info[2];
  ASSERT_TRUE(WaitFor([&] { return dds_take(late.r, samples, info, 2, 2) > 0; }));
  const auto* m = static_cast<const tf2_msgs_msg_dds__TFMessage_*>(samples[0]);
  std::map<std::string, const geometry_msgs_msg_dds__TransformStamped_*> by_child;
  for (uint32_t k = 0; k < m->transforms._length; ++k)
    by_child[m->transforms._buffer[k].child_frame_id] = &m->transforms._buffer[k];
  ASSERT_EQ(by_child.size(), 4u);
  EXPECT_STREQ(by_child.at("odom")->header.frame_id, "map");
  EXPECT_STREQ(by_child.at("imu_link")->header.frame_id, "base_link");
  const auto* cam = by_child.at("mast_camera");
  const auto* optical = by_child.at("mast_camera_optical_frame");
  EXPECT_STREQ(cam->header.frame_id, "base_link");
  EXPECT_STREQ(optical->header.frame_id, "mast_camera");
  EXPECT_DOUBLE_EQ(cam->transform.translation.x, 1.2);
  EXPECT_DOUBLE_EQ(cam->transform.translation.z, 1.6);
  const auto q = [](const geometry_msgs_msg_dds__TransformStamped_* t) {
    return std::array<double, 4>{t->transform.rotation.x, t->transform.rotation.y, t->transform.rotation.z,
                                 t->transform.rotation.w};
  };
  const std::array<double, 4> qc = q(cam), qo = q(optical);
  // the view direction: panned 0.3 rad left, tilted 0.35 rad down
  const std::array<double, 3> view = {std::cos(-0.35) * std::cos(0.3), std::cos(-0.35) * std::sin(0.3),
                                      std::sin(-0.35)};
  ExpectNear(Rotate(qc.data(), {1, 0, 0}), view, "camera x");
  ExpectNear(Rotate(qc.data(), Rotate(qo.data(), {0, 0, 1})), view, "optical z");
  // optical x is the image's right: level (no roll), to the right of the view
  ExpectNear(Rotate(qc.data(), Rotate(qo.data(), {1, 0, 0})), {std::sin(0.3), -std::cos(0.3), 0}, "optical x");
  ExpectNear(Rotate(qo.data(), {0, 1, 0}), {0, 0, -1}, "optical y down");
  dds_return_loan(late.r, samples, 1);
}

// A second simulator on the same domain and namespace (a stale one left
// running, say) writes the same topics: discovery finds each of its writers
// on this participant's topics, readers are not counted, and when it goes
// its writers are no longer listed.
TEST(Dds, AnotherSimulatorsWritersOnOurTopicsAreFound) {
  const DdsConfig c = TestConfig("foreign");
  DdsParticipant sim(c);
  DdsTelemetrySink sink(sim, 64, TestFrames());
  EXPECT_TRUE(sim.ForeignWriters().empty());
  const std::string odom = RosTopic(c.ns, "odom");
  {
    DdsParticipant stale_participant(c);
    PeerReader reader(stale_participant, &nav_msgs_msg_dds__Odometry__desc, odom, true, false);
    DdsTelemetrySink stale(stale_participant, 64, TestFrames());
    std::map<std::string, int> found;
    ASSERT_TRUE(WaitFor([&] {
      found = sim.ForeignWriters();
      return found.count(odom) && found.count("rt/tf_static") && found.count("rt/clock");
    })) << found.size() << " topics";
    EXPECT_EQ(found.at(odom), 1);  // its writer; its reader is not one
    EXPECT_EQ(found.at("rt/tf_static"), 1);
    EXPECT_EQ(found.count("ros_discovery_info"), 0u);  // neither announced a node
  }  // the stale simulator goes, its participant with it
  EXPECT_TRUE(WaitFor([&] { return sim.ForeignWriters().empty(); }));
}

// ros_discovery_info names the node and the GIDs of its entities: each
// writer GID is one that DDS discovery (DCPSPublication) reports for a
// Selene topic, as rmw's graph cache joins them.
TEST(Dds, RosDiscoveryInfoNamesTheNodeWithItsEntities) {
  const DdsConfig c = TestConfig("graph");
  DdsParticipant sim(c), peer(c);
  sim.AnnounceNode("selene");
  DdsTelemetrySink sink(sim);
  DdsCommandSource source(sim, RosTopic(c.ns, "cmd_vel"), {}, 0.25);
  EXPECT_THROW(sim.AnnounceNode("selene"), Error);
  DdsParticipant other(c);
  EXPECT_THROW(other.AnnounceNode("9lives"), Error);
  PeerReader graph(peer, &rmw_dds_common_msg_dds__ParticipantEntitiesInfo__desc, "ros_discovery_info", true, true);
  void* samples[4] = {nullptr};
  dds_sample_info_t info[4];
  const rmw_dds_common_msg_dds__ParticipantEntitiesInfo_* m = nullptr;
  // keep-last 1: the newest names all nine entities
  ASSERT_TRUE(WaitFor([&] {
    const int n = dds_read(graph.r, samples, info, 4, 4);
    if (n <= 0) return false;
    m = static_cast<const rmw_dds_common_msg_dds__ParticipantEntitiesInfo_*>(samples[n - 1]);
    if (m->node_entities_info_seq._length == 1 && m->node_entities_info_seq._buffer[0].reader_gid_seq._length == 1)
      return true;
    dds_return_loan(graph.r, samples, n);
    return false;
  }));
  const auto& node = m->node_entities_info_seq._buffer[0];
  EXPECT_STREQ(node.node_name, "selene");
  EXPECT_EQ(std::string(node.node_namespace), "/" + c.ns);
  EXPECT_EQ(node.writer_gid_seq._length, 8u);
  const auto guid = DdsParticipant::Guid(sim.handle());
  EXPECT_EQ(std::memcmp(m->gid.data, guid.data(), 16), 0);
  for (int k = 16; k < 24; ++k) EXPECT_EQ(m->gid.data[k], 0) << "Humble's Gid: the GUID, zero-padded";
  // what discovery says of each writer
  const dds_entity_t pubs = dds_create_reader(peer.handle(), DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr);
  std::map<std::string, std::string> topic_of;  // GUID bytes -> topic
  ASSERT_TRUE(WaitFor([&] {
    void* ps[64] = {nullptr};
    dds_sample_info_t pi[64];
    const int n = dds_read(pubs, ps, pi, 64, 64);
    for (int k = 0; k < n; ++k) {
      const auto* e = static_cast<const dds_builtintopic_endpoint_t*>(ps[k]);
      if (pi[k].valid_data) topic_of[std::string(reinterpret_cast<const char*>(e->key.v), 16)] = e->topic_name;
    }
    if (n > 0) dds_return_loan(pubs, ps, n);
    int found = 0;
    for (uint32_t k = 0; k < node.writer_gid_seq._length; ++k)
      found += topic_of.count(std::string(reinterpret_cast<const char*>(node.writer_gid_seq._buffer[k].data), 16));
    return found == 8;
  }));
  std::set<std::string> topics;
  for (uint32_t k = 0; k < node.writer_gid_seq._length; ++k)
    topics.insert(topic_of.at(std::string(reinterpret_cast<const char*>(node.writer_gid_seq._buffer[k].data), 16)));
  const std::set<std::string> expected = {RosTopic(c.ns, "odom"), RosTopic(c.ns, "imu"), RosTopic(c.ns, "joint_states"),
                                          RosTopic(c.ns, "battery_state"), RosTopic(c.ns, "selene/link_status"),
                                          "rt/clock", "rt/tf", "rt/tf_static"};
  EXPECT_EQ(topics, expected);
  dds_return_loan(graph.r, samples, 1);
  // the participant carries ROS 2's user data, as rmw's own do
  const dds_entity_t parts = dds_create_reader(peer.handle(), DDS_BUILTIN_TOPIC_DCPSPARTICIPANT, nullptr, nullptr);
  std::string user_data;
  ASSERT_TRUE(WaitFor([&] {
    void* ps[16] = {nullptr};
    dds_sample_info_t pi[16];
    const int n = dds_read(parts, ps, pi, 16, 16);
    for (int k = 0; k < n; ++k) {
      const auto* e = static_cast<const dds_builtintopic_participant_t*>(ps[k]);
      void* ud = nullptr;
      size_t size = 0;
      if (pi[k].valid_data && std::memcmp(e->key.v, guid.data(), 16) == 0 && dds_qget_userdata(e->qos, &ud, &size)) {
        user_data.assign(static_cast<const char*>(ud), size);
        dds_free(ud);
      }
    }
    if (n > 0) dds_return_loan(parts, ps, n);
    return !user_data.empty();
  }));
  EXPECT_EQ(user_data, "enclave=/;");
}

TEST(Dds, RosDistroNamesAreCheckedAndSizeTheGid) {
  EXPECT_EQ(RosDistroFromName("humble"), RosDistro::kHumble);
  EXPECT_EQ(RosDistroFromName("jazzy"), RosDistro::kJazzy);
  EXPECT_EQ(GidBytes(RosDistro::kHumble), 24u);
  EXPECT_EQ(GidBytes(RosDistro::kJazzy), 16u);
  try {
    RosDistroFromName("foxy");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'foxy'"), std::string::npos) << e.what();
  }
}

// A ROS 2 peer publishing another type on Selene's command topic: the
// types do not match, so nothing of it reaches the command source, and a
// proper Twist on the same topic still does.
TEST(Dds, APeerWithTheWrongTypeOnACommandTopicIsNotMatched) {
  const DdsConfig c = TestConfig("wrongtype");
  DdsParticipant sim(c), peer_participant(c), wrong_participant(c);
  const std::string topic = RosTopic(c.ns, "cmd_vel");
  DdsCommandSource source(sim, topic, {}, 0.25);
  const dds_entity_t t = dds_create_topic(wrong_participant.handle(), &nav_msgs_msg_dds__Odometry__desc, topic.c_str(),
                                          nullptr, nullptr);
  ASSERT_GT(t, 0);
  const dds_entity_t w = dds_create_writer(wrong_participant.handle(), t, nullptr, nullptr);
  ASSERT_GT(w, 0);
  nav_msgs_msg_dds__Odometry_ o{};
  o.header.frame_id = const_cast<char*>("odom");
  o.child_frame_id = const_cast<char*>("base_link");
  TwistPeer peer(peer_participant, topic);
  ASSERT_TRUE(WaitFor([&] { return peer.Matched(); }));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  dds_publication_matched_status_t st;
  ASSERT_EQ(dds_get_publication_matched_status(w, &st), 0);
  EXPECT_EQ(st.current_count, 0u);
  for (int k = 0; k < 5; ++k) dds_write(w, &o);
  peer.Send(0.4, 0.0);
  ASSERT_TRUE(WaitFor([&] { return source.stats().received >= 1; }));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(source.stats().received, 1u);
  EXPECT_EQ(source.stats().rejected, 0u);
  EXPECT_DOUBLE_EQ(source.Latch(CommandClockSeconds()).v, 0.4);
}

}  // namespace
}  // namespace selene::io

namespace selene::io {
namespace {

// The scenario keys of the ROS 2 topics: defaults, and a distribution that
// is not one named with its key and where it came from.
TEST(Dds, ScenarioKeysForClockAndDistribution) {
  Schema schema;
  AddIoSchema(&schema);
  const IoParams d = IoParamsFromConfig(LoadConfigFromString(schema, "io: {dds: {enabled: true}}\n", "s.yaml"));
  EXPECT_EQ(d.clock_rate_hz, 100);
  EXPECT_EQ(d.dds_config.ros_distro, RosDistro::kHumble);
  const IoParams j = IoParamsFromConfig(
      LoadConfigFromString(schema, "io: {dds: {ros_distro: jazzy, clock_rate_hz: 1000}}\n", "s.yaml"));
  EXPECT_EQ(j.dds_config.ros_distro, RosDistro::kJazzy);
  EXPECT_EQ(j.clock_rate_hz, 1000);
  try {
    IoParamsFromConfig(LoadConfigFromString(schema, "io: {dds: {ros_distro: iron}}\n", "s.yaml"));
    FAIL();
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("io.dds.ros_distro"), std::string::npos) << what;
    EXPECT_NE(what.find("s.yaml"), std::string::npos) << what;
    EXPECT_NE(what.find("'iron'"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace selene::io

namespace selene::io {
namespace {

// A camera's image and its pinhole model, in the optical frame /tf_static
// names, stamped with the time of the rendered state.
TEST(Dds, CameraImagesComeWithTheirCameraInfo) {
  const DdsConfig c = TestConfig("cam");
  DdsParticipant sim(c), peer(c);
  PeerReader image(peer, &sensor_msgs_msg_dds__CompressedImage__desc, RosTopic(c.ns, "navcam/image_raw/compressed"),
                   true, false);
  // a best-effort subscriber (rclcpp's SensorDataQoS) matches the reliable writer too
  PeerReader info(peer, &sensor_msgs_msg_dds__CameraInfo__desc, RosTopic(c.ns, "navcam/camera_info"), false, false);
  EXPECT_THROW(DdsCameraSink(sim, CameraModel{"navcam", 0, 480, 500, 500, 319.5, 239.5}), Error);
  DdsCameraSink sink(sim, CameraModel{"navcam", 640, 480, 554.3, 554.3, 319.5, 239.5});
  ASSERT_TRUE(WaitFor([&] { return image.Matched() && info.Matched(); }));
  const std::vector<uint8_t> jpeg = {0xFF, 0xD8, 0xFF, 0xE0, 1, 2, 3, 0xFF, 0xD9};
  ASSERT_TRUE(sink.Push(7.5, "jpeg", jpeg));
  void* samples[1] = {nullptr};
  dds_sample_info_t si;
  ASSERT_TRUE(WaitFor([&] { return dds_take(image.r, samples, &si, 1, 1) > 0; }));
  const auto* im = static_cast<const sensor_msgs_msg_dds__CompressedImage_*>(samples[0]);
  EXPECT_STREQ(im->header.frame_id, "navcam_optical_frame");
  EXPECT_STREQ(im->format, "jpeg");
  EXPECT_EQ(im->header.stamp.sec, 7);
  EXPECT_EQ(im->header.stamp.nanosec, 500000000u);
  EXPECT_EQ(std::vector<uint8_t>(im->data._buffer, im->data._buffer + im->data._length), jpeg);
  dds_return_loan(image.r, samples, 1);
  ASSERT_TRUE(WaitFor([&] { return dds_take(info.r, samples, &si, 1, 1) > 0; }));
  const auto* ci = static_cast<const sensor_msgs_msg_dds__CameraInfo_*>(samples[0]);
  EXPECT_STREQ(ci->header.frame_id, "navcam_optical_frame");
  EXPECT_EQ(ci->header.stamp.sec, 7);
  EXPECT_EQ(ci->width, 640u);
  EXPECT_EQ(ci->height, 480u);
  EXPECT_STREQ(ci->distortion_model, "plumb_bob");
  ASSERT_EQ(ci->d._length, 5u);
  for (uint32_t k = 0; k < 5; ++k) EXPECT_EQ(ci->d._buffer[k], 0.0);
  // K row-major, P = [K | 0]: a point on the optical axis lands on (cx, cy)
  EXPECT_EQ(ci->k[0], 554.3);
  EXPECT_EQ(ci->k[2], 319.5);
  EXPECT_EQ(ci->k[4], 554.3);
  EXPECT_EQ(ci->k[5], 239.5);
  EXPECT_EQ(ci->k[8], 1.0);
  EXPECT_EQ(ci->p[2], 319.5);
  EXPECT_EQ(ci->p[3], 0.0);
  EXPECT_EQ(ci->p[6], 239.5);
  EXPECT_EQ(ci->p[10], 1.0);
  EXPECT_EQ(ci->r[0] + ci->r[4] + ci->r[8], 3.0);
  dds_return_loan(info.r, samples, 1);
  EXPECT_EQ(sink.stats().published, 1u);
}

}  // namespace
}  // namespace selene::io
