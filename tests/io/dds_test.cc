// The DDS transport against a plain Cyclone DDS peer in the same process
// (its own participant, as a ROS 2 node would have): commands in with the
// ROS 2 names, types and QoS, telemetry out. Every participant is pinned to
// loopback by the shipped configuration; each test process takes its own
// domain id and namespace so that parallel tests never hear each other.
#include "selene/io/dds.h"

#include <dds/dds.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <thread>

#include <gtest/gtest.h>

#include "ros2.h"
#include "selene.h"
#include "selene/runtime/check.h"

namespace selene::io {
namespace {

DdsConfig TestConfig(const std::string& name) {
  DdsConfig c;
  c.domain_id = 1 + static_cast<uint32_t>(getpid() % 200);
  c.ns = "test" + std::to_string(getpid()) + "_" + name;
  return c;
}

bool WaitFor(const std::function<bool()>& done, double seconds = 5) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return done();
}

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
  EXPECT_STREQ(o->header.frame_id, "map");
  EXPECT_STREQ(o->child_frame_id, "base_link");
  EXPECT_DOUBLE_EQ(o->pose.pose.position.x, 3);
  EXPECT_DOUBLE_EQ(o->pose.pose.position.y, -4);
  EXPECT_NEAR(o->pose.pose.orientation.z, std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(o->pose.pose.orientation.w, std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(o->twist.twist.linear.x, 2, 1e-12);  // body frame
  EXPECT_NEAR(o->twist.twist.linear.y, 0, 1e-12);
  dds_return_loan(reader, samples, 1);
}

}  // namespace
}  // namespace selene::io
