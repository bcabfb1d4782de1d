// Lockstep co-simulation (io.dds.lockstep) with its controller on Fast DDS,
// ROS 2 Humble's middleware, as a Simulink model with ROS Toolbox would be
// one: `selene run` waits at each tick for the geometry_msgs/TwistStamped
// stamped with the tick's time, and the controller answers each odometry it
// reads with the command for the tick that starts at the odometry's stamp.
// The controller here is a deterministic function of the odometry it
// decodes, so two runs with it must send the same odometry byte for byte;
// one that answers late must too, one that mixes in commands for other
// ticks must be rejected each time and change nothing, and one that stops
// answering must end the run with an error naming the tick.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <future>
#include <iterator>
#include <limits>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "fastdds_peer.h"
#include "ros2PubSubTypes.h"
#include "scenario.h"
#include "support.h"

namespace {

namespace fs = std::filesystem;
using namespace eprosima::fastdds::dds;

constexpr int64_t kStepNs = 10'000'000;  // the scenarios' time.step_s

struct Outcome {
  int status = -1;  // selene's exit status
  std::string output;
};

// prefix: a command that runs selene, e.g. "timeout -s INT 3"
Outcome RunSelene(const std::string& args, const std::string& prefix = "") {
  const std::string cmd = prefix + " " + selene_test::SeleneBinary() + " " + args + " 2>&1";
  Outcome o;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return {-1, "popen failed"};
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, pipe)) > 0) o.output.append(buf, n);
  const int status = pclose(pipe);
  o.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return o;
}

// How the controller answers.
enum class Behaviour {
  kPrompt,      // at once
  kLate,        // every 7th tick after 20 to 60 ms, tick 50 after 300 ms
  kWrongTicks,  // every tenth tick (3, 13, ...) first a stale, an ahead, an off-tick and a non-finite command
  kStalls,      // not from tick 40 on
};
constexpr int64_t kStallTick = 40;

// The controller: a Fast DDS participant of its own that reads the run's
// odometry as bytes, decodes them, and answers each with a TwistStamped
// carrying the odometry's stamp: steer towards (6, 2) m at up to 1 m/s.
class Controller {
 public:
  Controller(int domain, const std::string& ns, Behaviour behaviour) : behaviour_(behaviour) {
    p_ = selene_test::LoopbackParticipant(domain);
    if (p_ == nullptr) return;
    TypeSupport odom_type(new selene_test::RawType("nav_msgs::msg::dds_::Odometry_"));
    TypeSupport cmd_type(new geometry_msgs::msg::dds_::TwistStamped_PubSubType());
    odom_type.register_type(p_);
    cmd_type.register_type(p_);
    Topic* odom = p_->create_topic("rt/" + ns + "/odom", odom_type.get_type_name(), TOPIC_QOS_DEFAULT);
    Topic* cmd = p_->create_topic("rt/" + ns + "/cmd_vel", cmd_type.get_type_name(), TOPIC_QOS_DEFAULT);
    DataReaderQos rq = DATAREADER_QOS_DEFAULT;
    rq.reliability().kind = RELIABLE_RELIABILITY_QOS;
    rq.history().kind = KEEP_ALL_HISTORY_QOS;
    reader_ = p_->create_subscriber(SUBSCRIBER_QOS_DEFAULT)->create_datareader(odom, rq);
    DataWriterQos wq = DATAWRITER_QOS_DEFAULT;
    wq.reliability().kind = RELIABLE_RELIABILITY_QOS;
    wq.history().kind = KEEP_LAST_HISTORY_QOS;
    wq.history().depth = 10;
    writer_ = p_->create_publisher(PUBLISHER_QOS_DEFAULT)->create_datawriter(cmd, wq);
  }
  ~Controller() {
    Stop();
    if (p_ != nullptr) {
      p_->delete_contained_entities();
      DomainParticipantFactory::get_instance()->delete_participant(p_);
    }
  }
  bool ok() const { return p_ != nullptr && reader_ != nullptr && writer_ != nullptr; }
  void Start() {
    thread_ = std::thread([this] { Run(); });
  }
  void Stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  // every odometry sample as it came, CDR bytes with their encapsulation
  // after Stop
  const std::vector<std::vector<uint8_t>>& odometry() const { return odometry_; }
  // the odometry samples so far, at any time
  size_t count() const { return count_.load(); }
  int wrong_sent() const { return wrong_sent_; }

 private:
  void Send(int32_t sec, uint32_t nanosec, double v, double w) {
    geometry_msgs::msg::dds_::TwistStamped_ m;
    m.header().stamp().sec(sec);
    m.header().stamp().nanosec(nanosec);
    m.header().frame_id("base_link");
    m.twist().linear().x(v);
    m.twist().angular().z(w);
    writer_->write(&m);
  }
  static void Split(int64_t ns, int32_t* sec, uint32_t* nanosec) {
    *sec = static_cast<int32_t>(ns / 1'000'000'000);
    *nanosec = static_cast<uint32_t>(ns % 1'000'000'000);
  }

  void Answer(std::vector<uint8_t>& bytes) {
    nav_msgs::msg::dds_::Odometry_ o;
    eprosima::fastcdr::FastBuffer buffer(reinterpret_cast<char*>(bytes.data()), bytes.size());
    eprosima::fastcdr::Cdr cdr(buffer, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN, eprosima::fastcdr::Cdr::DDS_CDR);
    cdr.read_encapsulation();
    o.deserialize(cdr);
    const int32_t sec = o.header().stamp().sec();
    const uint32_t nanosec = o.header().stamp().nanosec();
    const int64_t ns = int64_t{sec} * 1'000'000'000 + nanosec;
    const int64_t tick = ns / kStepNs;
    // the command: a function of the odometry only
    const auto& pose = o.pose().pose();
    const auto& q = pose.orientation();
    const double yaw = std::atan2(2 * (q.w() * q.z() + q.x() * q.y()), 1 - 2 * (q.y() * q.y() + q.z() * q.z()));
    const double dx = 6 - pose.position().x(), dy = 2 - pose.position().y();
    const double v = std::min(1.0, 0.5 * std::hypot(dx, dy));
    const double w = std::clamp(1.5 * std::remainder(std::atan2(dy, dx) - yaw, 2 * M_PI), -0.5, 0.5);
    switch (behaviour_) {
      case Behaviour::kPrompt:
        break;
      case Behaviour::kLate:
        if (tick % 7 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(20 + 40 * (tick % 2)));
        if (tick == 50) std::this_thread::sleep_for(std::chrono::milliseconds(300));
        break;
      case Behaviour::kWrongTicks:
        if (tick % 10 == 3) {
          int32_t s;
          uint32_t n;
          Split(ns - kStepNs, &s, &n);  // the tick before: it has run
          Send(s, n, 2.5, 0.9);
          Split(ns + kStepNs, &s, &n);  // the next tick: not yet
          Send(s, n, -2.5, -0.9);
          Split(ns + kStepNs / 2, &s, &n);  // between two ticks
          Send(s, n, 2.0, 0.0);
          Send(sec, nanosec, std::numeric_limits<double>::quiet_NaN(), 0.0);  // the right tick, not finite
          wrong_sent_ += 4;
        }
        break;
      case Behaviour::kStalls:
        if (tick >= kStallTick) return;
        break;
    }
    Send(sec, nanosec, v, w);
  }

  void Run() {
    // the first answer only once the command writer has matched Selene's
    // reader: a command written before that would reach nobody
    PublicationMatchedStatus st;
    while (!stop_ && (writer_->get_publication_matched_status(st), st.current_count == 0))
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    while (!stop_) {
      if (!reader_->wait_for_unread_message(eprosima::fastrtps::Duration_t(0, 20'000'000))) continue;
      std::vector<uint8_t> bytes;
      SampleInfo info;
      while (reader_->take_next_sample(&bytes, &info) == ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        odometry_.push_back(bytes);
        ++count_;
        Answer(bytes);
      }
    }
  }

  Behaviour behaviour_;
  DomainParticipant* p_ = nullptr;
  DataReader* reader_ = nullptr;
  DataWriter* writer_ = nullptr;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::vector<std::vector<uint8_t>> odometry_;
  std::atomic<size_t> count_{0};
  int wrong_sent_ = 0;
};

struct LockstepRun {
  Outcome outcome;
  std::vector<std::vector<uint8_t>> odometry;
  nlohmann::json report;
  std::string telemetry_csv;
  int wrong_sent = 0;
};

// A lockstep run of `duration_s` simulated seconds against a controller
// that behaves so; interrupt_s > 0: SIGINT to selene after that long.
LockstepRun Lockstep(const std::string& name, Behaviour behaviour, double duration_s, double timeout_s,
                     double interrupt_s = 0) {
  const int domain = 1 + (getpid() + 37) % 200;
  const std::string ns = "ls" + std::to_string(getpid()) + "_" + name;
  const fs::path dir = selene_test::TempDir("lockstep_" + name);
  const fs::path scenario = selene_test::Scenario()
                                .Time(1e-9 * kStepNs, duration_s)
                                .Multibody(selene_test::LerVehicle())
                                .ExternalCommand()
                                .Set("io.telemetry_log_hz", 100)
                                .Set("io.dds.enabled", true)
                                .Set("io.dds.domain_id", domain)
                                .Set("io.dds.namespace", ns)
                                .Set("io.dds.lockstep", true)
                                .Set("io.dds.lockstep_timeout_s", timeout_s)
                                .Write(dir / "s.yaml");
  LockstepRun r;
  Controller controller(domain, ns, behaviour);
  if (!controller.ok()) {
    r.outcome.output = "the Fast DDS controller could not be made";
    return r;
  }
  controller.Start();
  r.outcome = RunSelene("run " + scenario.string() + " --out " + (dir / "out").string(),
                        interrupt_s > 0 ? "timeout --preserve-status -s INT " + std::to_string(interrupt_s) : "");
  // the last odometry is on the wire when selene ends: until the controller
  // has seen nothing new for 300 ms (at most 5 s)
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  for (size_t seen = controller.count(); std::chrono::steady_clock::now() < end;) {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    if (controller.count() == seen) break;
    seen = controller.count();
  }
  controller.Stop();
  r.odometry = controller.odometry();
  r.wrong_sent = controller.wrong_sent();
  std::ifstream report(dir / "out/report.json");
  if (report) r.report = nlohmann::json::parse(report, nullptr, false);
  std::ifstream csv(dir / "out/telemetry.csv");
  r.telemetry_csv.assign(std::istreambuf_iterator<char>(csv), std::istreambuf_iterator<char>());
  return r;
}

// The telemetry log without its last two columns (the commands received
// and rejected so far): the rover's state, line by line.
std::string StateColumns(const std::string& csv) {
  std::istringstream in(csv);
  std::string out, line;
  while (std::getline(in, line)) {
    for (int k = 0; k < 2 && line.rfind(',') != std::string::npos; ++k) line.resize(line.rfind(','));
    out += line + "\n";
  }
  return out;
}

// The stamp of an odometry sample's header (after the 4-byte encapsulation,
// little endian as Selene writes): nanoseconds.
int64_t StampNs(const std::vector<uint8_t>& b) {
  if (b.size() < 12) return -1;
  int32_t sec;
  uint32_t nanosec;
  std::memcpy(&sec, b.data() + 4, 4);
  std::memcpy(&nanosec, b.data() + 8, 4);
  return int64_t{sec} * 1'000'000'000 + nanosec;
}

// The run's odometry, one per tick and the start's, each stamped with its tick's end.
void ExpectOnePerTick(const LockstepRun& r, int64_t ticks) {
  ASSERT_EQ(r.odometry.size(), static_cast<size_t>(ticks + 1));
  for (int64_t k = 0; k <= ticks; ++k) ASSERT_EQ(StampNs(r.odometry[k]), k * kStepNs) << "odometry " << k;
}

void Print(const char* what, const LockstepRun& r) {
  const auto& ls = r.report["lockstep"];
  std::printf("%s: %zu odometry, %lld ticks in %.3f s wall (%.0f ticks/s), wait p50 %.0f us p99 %.0f us max %.0f us\n",
              what, r.odometry.size(), r.report["ticks"].get<long long>(), r.report["wall_time_s"].get<double>(),
              r.report["ticks"].get<double>() / r.report["wall_time_s"].get<double>(), ls["wait_us"]["p50"].get<double>(),
              ls["wait_us"]["p99"].get<double>(), ls["wait_us"]["max"].get<double>());
}

TEST(LockstepFastDds, EveryTickWaitsForItsCommandAndTwoRunsSendTheSameOdometry) {
  const LockstepRun a = Lockstep("same_a", Behaviour::kPrompt, 3, 5);
  ASSERT_EQ(a.outcome.status, 0) << a.outcome.output;
  const LockstepRun b = Lockstep("same_b", Behaviour::kPrompt, 3, 5);
  ASSERT_EQ(b.outcome.status, 0) << b.outcome.output;
  Print("prompt controller, run 1", a);
  Print("prompt controller, run 2", b);
  ExpectOnePerTick(a, 300);
  const auto& ls = a.report["lockstep"];
  EXPECT_EQ(a.report["ticks"], 300);
  EXPECT_EQ(ls["ticks_answered"], 300);
  EXPECT_EQ(ls["commands_taken"], 300);
  EXPECT_GE(ls["commands_received"], 300);  // and perhaps the answer to the last odometry, after the last tick
  EXPECT_EQ(ls["rejected"], 0);
  EXPECT_EQ(ls["timed_out"], false);
  EXPECT_EQ(a.report["mode"], "batch");
  EXPECT_EQ(a.report["commands"]["source"], "lockstep:rt/ls" + std::to_string(getpid()) + "_same_a/cmd_vel");
  // the controller drove the rover: towards (6, 2), turning left
  EXPECT_GT(a.report["distance_m"].get<double>(), 0.5);
  EXPECT_GT(a.report["final_position_m"][1].get<double>(), 0.0);
  // bit for bit, on the wire and in the telemetry log
  ASSERT_EQ(a.odometry.size(), b.odometry.size());
  for (size_t k = 0; k < a.odometry.size(); ++k) ASSERT_EQ(a.odometry[k], b.odometry[k]) << "odometry " << k;
  EXPECT_FALSE(a.telemetry_csv.empty());
  EXPECT_EQ(a.telemetry_csv, b.telemetry_csv);
}

TEST(LockstepFastDds, LateAnswersSlowTheRunButChangeNothing) {
  const LockstepRun prompt = Lockstep("late_ref", Behaviour::kPrompt, 1, 5);
  ASSERT_EQ(prompt.outcome.status, 0) << prompt.outcome.output;
  const LockstepRun late = Lockstep("late", Behaviour::kLate, 1, 5);
  ASSERT_EQ(late.outcome.status, 0) << late.outcome.output;
  Print("late controller", late);
  ExpectOnePerTick(late, 100);
  EXPECT_EQ(late.report["lockstep"]["ticks_answered"], 100);
  EXPECT_EQ(late.report["lockstep"]["rejected"], 0);
  // tick 50 waited the 300 ms its command took (the wait is measured, not asserted to any bound but this)
  EXPECT_GE(late.report["lockstep"]["wait_us"]["max"].get<double>(), 250e3);
  ASSERT_EQ(late.odometry.size(), prompt.odometry.size());
  for (size_t k = 0; k < late.odometry.size(); ++k) ASSERT_EQ(late.odometry[k], prompt.odometry[k]) << "odometry " << k;
  EXPECT_EQ(late.telemetry_csv, prompt.telemetry_csv);
}

TEST(LockstepFastDds, CommandsForOtherTicksAreRejectedCountedAndChangeNothing) {
  const LockstepRun prompt = Lockstep("wrong_ref", Behaviour::kPrompt, 1, 5);
  ASSERT_EQ(prompt.outcome.status, 0) << prompt.outcome.output;
  const LockstepRun wrong = Lockstep("wrong", Behaviour::kWrongTicks, 1, 5);
  ASSERT_EQ(wrong.outcome.status, 0) << wrong.outcome.output;
  ExpectOnePerTick(wrong, 100);
  // ticks 3, 13, ..., 93: ten of them, four wrong commands each
  const auto& ls = wrong.report["lockstep"];
  EXPECT_EQ(wrong.wrong_sent, 40);
  EXPECT_EQ(ls["ticks_answered"], 100);
  EXPECT_EQ(ls["commands_taken"], 140);
  EXPECT_EQ(ls["rejected_stale"], 10);
  EXPECT_EQ(ls["rejected_ahead"], 10);
  EXPECT_EQ(ls["rejected_off_tick"], 10);
  EXPECT_EQ(ls["rejected_invalid"], 10);
  EXPECT_EQ(ls["last_rejection"], "tick 93 (t = 0.93 s) rejected a command: linear.x = nan");
  const std::string& log = wrong.outcome.output;
  EXPECT_NE(log.find("lockstep: tick 3 (t = 0.03 s) rejected a command: stamped 0.02 s, for tick 2, which has run: "
                     "stale"), std::string::npos) << log;
  EXPECT_NE(log.find("lockstep: tick 3 (t = 0.03 s) rejected a command: stamped 0.04 s, for tick 4, one tick ahead: a "
                     "tick takes only the command stamped with its own time"), std::string::npos) << log;
  EXPECT_NE(log.find("lockstep: tick 3 (t = 0.03 s) rejected a command: stamped 0.035 s, the time of no tick (ticks "
                     "are 0.01 s apart, from 0)"), std::string::npos) << log;
  EXPECT_NE(log.find("lockstep: 40 commands rejected (10 stale, 10 ahead, 10 at no tick's time, 10 invalid)"),
            std::string::npos) << log;
  // the rejected commands had no effect: the same odometry as without them
  ASSERT_EQ(wrong.odometry.size(), prompt.odometry.size());
  for (size_t k = 0; k < wrong.odometry.size(); ++k)
    ASSERT_EQ(wrong.odometry[k], prompt.odometry[k]) << "odometry " << k;
  EXPECT_FALSE(prompt.telemetry_csv.empty());
  EXPECT_EQ(StateColumns(wrong.telemetry_csv), StateColumns(prompt.telemetry_csv));
  EXPECT_NE(wrong.telemetry_csv, prompt.telemetry_csv);  // the counts of commands differ
}

TEST(LockstepFastDds, AStalledControllerEndsTheRunWithAnErrorNamingTheTick) {
  const LockstepRun r = Lockstep("stall", Behaviour::kStalls, 3, 1);
  EXPECT_EQ(r.outcome.status, 1) << r.outcome.output;
  const std::string error = "lockstep: no command for tick 40 (t = 0.4 s) on rt/ls" + std::to_string(getpid()) +
                            "_stall/cmd_vel within 1 s (io.dds.lockstep_timeout_s); ticks 0 to 39 were answered";
  EXPECT_NE(r.outcome.output.find("selene: error: " + error), std::string::npos) << r.outcome.output;
  // the run stopped cleanly: the report written, with the ticks that ran and the error
  ASSERT_TRUE(r.report.is_object()) << r.outcome.output;
  EXPECT_EQ(r.report["ticks"], kStallTick);
  EXPECT_EQ(r.report["error"], error);
  EXPECT_EQ(r.report["lockstep"]["timed_out"], true);
  EXPECT_EQ(r.report["lockstep"]["ticks_answered"], kStallTick);
  // and each tick that ran sent its odometry
  ExpectOnePerTick(r, kStallTick);
}

// Ctrl-C while a tick waits: the run stops there as any run does on SIGINT.
TEST(LockstepFastDds, AnInterruptDuringAWaitStopsTheRunCleanly) {
  const LockstepRun r = Lockstep("interrupt", Behaviour::kStalls, 3, 60, /*interrupt_s=*/4);
  EXPECT_EQ(r.outcome.status, 130) << r.outcome.output;
  ASSERT_TRUE(r.report.is_object()) << r.outcome.output;
  EXPECT_EQ(r.report["interrupted"], true);
  EXPECT_TRUE(r.report["error"].is_null());
  EXPECT_EQ(r.report["ticks"], kStallTick);
  EXPECT_EQ(r.report["lockstep"]["timed_out"], false);
  ExpectOnePerTick(r, kStallTick);
}

TEST(LockstepFastDds, NoControllerEndsTheRunNamingWhatIsMissing) {
  const int domain = 1 + (getpid() + 53) % 200;
  const fs::path dir = selene_test::TempDir("lockstep_none");
  const std::string ns = "none" + std::to_string(getpid());
  const fs::path scenario = selene_test::Scenario()
                                .Multibody(selene_test::LerVehicle())
                                .ExternalCommand()
                                .Set("io.dds.enabled", true)
                                .Set("io.dds.domain_id", domain)
                                .Set("io.dds.namespace", ns)
                                .Set("io.dds.lockstep", true)
                                .Set("io.dds.lockstep_connect_s", 0.3)
                                .Write(dir / "s.yaml");
  const Outcome o = RunSelene("run " + scenario.string() + " --out " + (dir / "out").string());
  EXPECT_EQ(o.status, 1) << o.output;
  EXPECT_NE(o.output.find("selene: error: lockstep: no controller within 0.3 s (io.dds.lockstep_connect_s): no writer "
                          "of geometry_msgs/msg/TwistStamped on rt/" + ns + "/cmd_vel and no reader of "
                          "nav_msgs/msg/Odometry on rt/" + ns + "/odom outside Selene"),
            std::string::npos) << o.output;
}

TEST(LockstepFastDds, LockstepKeysAreChecked) {
  const fs::path dir = selene_test::TempDir("lockstep_keys");
  const auto lockstep = [] {
    return selene_test::Scenario().Multibody(selene_test::LerVehicle()).ExternalCommand().Set("io.dds.lockstep", true);
  };
  const fs::path no_dds = lockstep().Write(dir / "no_dds.yaml");
  Outcome o = RunSelene("run " + no_dds.string() + " --out " + (dir / "out").string());
  EXPECT_EQ(o.status, 1);
  EXPECT_NE(o.output.find("key 'io.dds.lockstep' (" + no_dds.string() + ":"), std::string::npos) << o.output;
  EXPECT_NE(o.output.find("): lockstep needs io.dds.enabled: true"), std::string::npos) << o.output;
  const fs::path realtime = lockstep().Set("io.dds.enabled", true).Realtime().Write(dir / "realtime.yaml");
  o = RunSelene("run " + realtime.string() + " --out " + (dir / "out").string());
  EXPECT_EQ(o.status, 1);
  EXPECT_NE(o.output.find("key 'loop.mode' (" + realtime.string() + ":"), std::string::npos) << o.output;
  EXPECT_NE(o.output.find("): realtime does not go with io.dds.lockstep"), std::string::npos) << o.output;
  std::ofstream(dir / "w.csv") << "x_m,y_m,dwell_s\n10,0,0\n";
  const fs::path navigator = lockstep().Set("io.dds.enabled", true).Set("rover.command", "navigator")
                                 .Waypoints("w.csv", 1.0).Write(dir / "navigator.yaml");
  o = RunSelene("run " + navigator.string() + " --out " + (dir / "out").string());
  EXPECT_EQ(o.status, 1);
  EXPECT_NE(o.output.find("io.dds.lockstep needs rover.command: external"), std::string::npos) << o.output;
  const fs::path with_dds = lockstep().Set("io.dds.enabled", true).Write(dir / "with_dds.yaml");
  o = RunSelene("replay " + selene_test::SourceDir() + "/tools/scenarios/field_trial_commands.csv --scenario " +
                with_dds.string() + " --out " + (dir / "out").string());
  EXPECT_EQ(o.status, 1);
  EXPECT_NE(o.output.find("io.dds.lockstep: the lockstep controller drives the rover, so there can be no replay"),
            std::string::npos) << o.output;
}

}  // namespace
