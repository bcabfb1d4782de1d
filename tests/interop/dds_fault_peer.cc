// dds_fault_peer: the controller side of the network-fault tests, a lean
// Cyclone DDS peer (run by netem_link in namespace B, across the impaired
// link from `selene run`). It sends --commands geometry_msgs/Twist on
// rt/<ns>/cmd_vel at --rate-hz on ROS 2's reliable QoS with a keep-all
// history (nothing unacknowledged is overwritten: reliable delivery is
// the protocol's alone), command k (1-based) carrying k in angular.z as k
// * 1e-4 rad/s so that the receiver can tell order and gaps; waits for
// every command to be acknowledged; and meanwhile counts the best-effort
// /clock it receives: samples, the samples missing between them (gaps in
// the stamps, --clock-period-s apart as published; Cyclone 0.10 reports no
// sample-lost status on a best-effort reader) and stamps that went
// backwards (a best-effort reader drops a sample older than one it has). --partition-after K cuts the link (SIGUSR1
// to $NETEM_LINK_PID) after command K for --partition-ms, and sends on.
// Before the first command it probes: a zero Twist every 200 ms until
// selene's selene/link_status counts one received. Its reader is volatile
// (ROS 2's default), so what the peer writes before that reader has
// discovered the peer's writer is never delivered, though this side's
// writer has matched already; after it, nothing is lost.
// Prints one JSON object.
#include <dds/dds.h>
#include <signal.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "ros2.h"
#include "selene.h"
#include "selene/io/dds.h"
#include "selene/runtime/check.h"

namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

void SignalLink(int sig) {
  const char* pid = std::getenv("NETEM_LINK_PID");
  SELENE_THROW_UNLESS(pid != nullptr && std::atoi(pid) > 0,
                      "--partition-after needs NETEM_LINK_PID (run by netem_link)");
  SELENE_THROW_UNLESS(kill(std::atoi(pid), sig) == 0, "cannot signal netem_link {}", pid);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"dds_fault_peer: reliable commands out, best-effort /clock in, across an impaired link"};
  std::string config_file, ns;
  uint32_t domain = 0;
  int commands = 100, partition_after = 0;
  double rate_hz = 20, linear = 0.3, partition_ms = 0, match_s = 60, ack_s = 30, linger_s = 1, clock_period_s = 0.01;
  app.add_option("--config", config_file, "Cyclone DDS XML configuration")->required()->check(CLI::ExistingFile);
  app.add_option("--domain", domain, "DDS domain id")->check(CLI::Range(0, 230));
  app.add_option("--ns", ns, "ROS 2 namespace of the rover");
  app.add_option("--commands", commands, "commands to send")->check(CLI::Range(1, 9999));
  app.add_option("--rate-hz", rate_hz, "command rate")->check(CLI::Range(0.1, 1000.0));
  app.add_option("--linear", linear, "linear.x of every command (m/s)")->check(CLI::Range(-2.0, 2.0));
  app.add_option("--partition-after", partition_after, "cut the link after this command (0: never)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--partition-ms", partition_ms, "for this long")->check(CLI::Range(0.0, 60000.0));
  app.add_option("--match-s", match_s, "wait this long for selene's command reader")->check(CLI::PositiveNumber);
  app.add_option("--ack-s", ack_s, "wait this long for the acknowledgements")->check(CLI::PositiveNumber);
  app.add_option("--linger-s", linger_s, "keep counting /clock this long after the acknowledgements")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--clock-period-s", clock_period_s, "the simulated time between two /clock samples")
      ->check(CLI::Range(1e-4, 10.0));
  CLI11_PARSE(app, argc, argv);
  try {
    selene::io::DdsConfig c;
    c.domain_id = domain;
    c.ns = ns;
    c.config_file = config_file;
    selene::io::DdsParticipant p(c);
    const Clock::time_point t0 = Clock::now();

    const std::string cmd_topic = selene::io::RosTopic(ns, "cmd_vel");
    const dds_entity_t tt =
        dds_create_topic(p.handle(), &geometry_msgs_msg_dds__Twist__desc, cmd_topic.c_str(), nullptr, nullptr);
    dds_qos_t* q = dds_create_qos();
    dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
    const dds_entity_t w = dds_create_writer(p.handle(), tt, q, nullptr);
    dds_delete_qos(q);
    const dds_entity_t ct =
        dds_create_topic(p.handle(), &rosgraph_msgs_msg_dds__Clock__desc, "rt/clock", nullptr, nullptr);
    q = dds_create_qos();
    dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
    dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
    const dds_entity_t r = dds_create_reader(p.handle(), ct, q, nullptr);
    dds_delete_qos(q);
    SELENE_THROW_UNLESS(tt > 0 && w > 0 && ct > 0 && r > 0, "creating the peer's topics, writer and reader");

    // /clock: every sample taken as it comes (a thread of its own)
    struct ClockCount {
      uint64_t received = 0, missing = 0, backwards = 0;
      int64_t first_ns = -1, last_ns = -1;
    } clk;
    std::atomic<bool> done{false};
    std::thread reader([&] {
      void* samples[64] = {};
      dds_sample_info_t infos[64];
      while (!done.load()) {
        const int n = dds_take(r, samples, infos, 64, 64);
        for (int k = 0; k < n; ++k) {
          if (!infos[k].valid_data) continue;
          const auto* m = static_cast<const rosgraph_msgs_msg_dds__Clock_*>(samples[k]);
          const int64_t t = int64_t{m->clock.sec} * 1000000000 + m->clock.nanosec;
          if (clk.first_ns < 0) clk.first_ns = t;
          if (t < clk.last_ns) ++clk.backwards;
          if (clk.last_ns >= 0 && t > clk.last_ns)
            clk.missing += static_cast<uint64_t>(
                std::max<int64_t>(0, std::llround((t - clk.last_ns) * 1e-9 / clock_period_s) - 1));
          clk.last_ns = std::max(clk.last_ns, t);
          ++clk.received;
        }
        if (n > 0) dds_return_loan(r, samples, n);
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
      }
    });
    struct Join {
      std::atomic<bool>* done;
      std::thread* t;
      ~Join() {
        if (t == nullptr) return;
        done->store(true);
        t->join();
      }
    } join{&done, &reader};

    // selene's command reader, across the link
    for (;;) {
      dds_publication_matched_status_t s;
      if (dds_get_publication_matched_status(w, &s) == 0 && s.current_count > 0) break;
      SELENE_THROW_UNLESS(Since(t0) < match_s, "no command reader on {} within {} s", cmd_topic, match_s);
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    const double matched_s = Since(t0);
    // probes until selene has taken one (it has then matched this writer)
    const std::string status_topic = selene::io::RosTopic(ns, "selene/link_status");
    const dds_entity_t st =
        dds_create_topic(p.handle(), &selene_msgs_msg_dds__LinkStatus__desc, status_topic.c_str(), nullptr, nullptr);
    q = dds_create_qos();
    dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
    const dds_entity_t sr = dds_create_reader(p.handle(), st, q, nullptr);
    dds_delete_qos(q);
    SELENE_THROW_UNLESS(st > 0 && sr > 0, "creating the reader of {}", status_topic);
    int probes = 0;
    for (bool taken = false; !taken;) {
      SELENE_THROW_UNLESS(Since(t0) < match_s, "selene took none of {} probes within {} s", probes, match_s);
      geometry_msgs_msg_dds__Twist_ zero{};
      if (dds_write(w, &zero) == DDS_RETCODE_OK) ++probes;
      for (int k = 0; k < 20 && !taken; ++k) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
        void* sample[1] = {nullptr};
        dds_sample_info_t info[1];
        if (dds_take(sr, sample, info, 1, 1) == 1) {
          taken = info[0].valid_data &&
                  static_cast<const selene_msgs_msg_dds__LinkStatus_*>(sample[0])->commands_received > 0;
          dds_return_loan(sr, sample, 1);
        }
      }
    }
    const double probed_s = Since(t0);
    int write_failed = 0;
    double partition_at_s = -1, healed_at_s = -1;
    const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / rate_hz));
    Clock::time_point next = Clock::now(), heal_at{};
    for (int k = 1; k <= commands; ++k) {
      std::this_thread::sleep_until(next);
      next += period;
      geometry_msgs_msg_dds__Twist_ m{};
      m.linear.x = linear;
      m.angular.z = k * 1e-4;
      if (dds_write(w, &m) != DDS_RETCODE_OK) ++write_failed;
      if (k == partition_after) {
        SignalLink(SIGUSR1);
        partition_at_s = Since(t0);
        heal_at = Clock::now() +
                  std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double, std::milli>(partition_ms));
      }
      if (partition_at_s >= 0 && healed_at_s < 0 && Clock::now() >= heal_at) {
        SignalLink(SIGUSR2);
        healed_at_s = Since(t0);
      }
    }
    if (partition_at_s >= 0 && healed_at_s < 0) {
      std::this_thread::sleep_until(heal_at);
      SignalLink(SIGUSR2);
      healed_at_s = Since(t0);
    }
    const double sent_s = Since(t0);
    const dds_return_t acked = dds_wait_for_acks(w, DDS_SECS(static_cast<int64_t>(ack_s)));
    const double acked_s = Since(t0);
    std::this_thread::sleep_for(std::chrono::duration<double>(linger_s));
    done.store(true);
    reader.join();
    join.t = nullptr;
    const nlohmann::json j = {{"sent", commands},
                              {"write_failed", write_failed},
                              {"all_acknowledged", acked == DDS_RETCODE_OK},
                              {"matched_s", matched_s},
                              {"probes", probes},
                              {"probed_s", probed_s},
                              {"sent_s", sent_s},
                              {"acknowledged_s", acked_s},
                              {"partition_at_s", partition_at_s},
                              {"healed_at_s", healed_at_s},
                              {"clock",
                               {{"received", clk.received},
                                {"missing", clk.missing},
                                {"backwards", clk.backwards},
                                {"first_ns", clk.first_ns},
                                {"last_ns", clk.last_ns}}}};
    std::printf("%s\n", j.dump().c_str());
  } catch (const selene::Error& e) {
    std::fprintf(stderr, "dds_fault_peer: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
