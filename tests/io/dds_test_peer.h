// What the DDS tests share (dds_test.cc, ros2_layout_test.cc): a domain and
// namespace of the test process's own, a bounded wait, and the QoS of a
// test's peer reader.
#pragma once

#include <dds/dds.h>
#include <unistd.h>

#include <chrono>
#include <functional>
#include <string>
#include <thread>

#include "selene/io/dds.h"

namespace selene_test {

// A domain and a namespace "<prefix><pid>_<name>" of this process's own, so
// that test binaries run in parallel never see each other's topics.
inline selene::io::DdsConfig DdsTestConfig(const std::string& prefix, const std::string& name) {
  selene::io::DdsConfig c;
  c.domain_id = 1 + static_cast<uint32_t>(getpid() % 200);
  c.ns = prefix + std::to_string(getpid()) + "_" + name;
  return c;
}

// Polls done() every 2 ms for up to `seconds`; its last answer.
inline bool WaitFor(const std::function<bool()>& done, double seconds = 5) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return done();
}

// A reader that keeps every sample of `topic`, reliable or best effort,
// transient local when asked (a late joiner of latched topics).
inline dds_entity_t CreatePeerReader(dds_entity_t participant, dds_entity_t topic, bool reliable,
                                     bool transient_local) {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, reliable ? DDS_RELIABILITY_RELIABLE : DDS_RELIABILITY_BEST_EFFORT, DDS_MSECS(100));
  dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
  if (transient_local) dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
  const dds_entity_t r = dds_create_reader(participant, topic, q, nullptr);
  dds_delete_qos(q);
  return r;
}

}  // namespace selene_test
