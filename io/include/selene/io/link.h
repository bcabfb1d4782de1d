// The Earth–Moon link: what the operator sends arrives at the rover late,
// and what the rover sends arrives at the operator late; some never
// arrives; images must fit the link's bandwidth.
//
// Each direction is a DelayLine: a message sent at t arrives at
//   t + delay + processing + jitter,  jitter ~ |N(0, jitter_s)| (one-sided:
// nothing beats light time), unless it is lost (probability loss). The
// line keeps order (a later message never overtakes an earlier one: a
// serial link), so an arrival is at least the previous arrival. Seeded:
// the same seed gives the same arrivals and losses.
//
// Images (ImageLink): a frame of n bytes occupies the downlink for
// 8 n / bandwidth seconds after the previous frame has left; a frame that
// would wait longer than max_queue_s is first offered for degradation
// (re-encoding smaller, e.g. a lower JPEG quality) and dropped when even
// that does not fit. Arrival = departure end + delay + processing + jitter.
//
// Light time Earth–Moon: 1.28 s at the mean distance 384,400 km (c =
// 299,792.458 km/s); the default each way.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <string>
#include <utility>

#include "selene/runtime/check.h"
#include "selene/runtime/config.h"
#include "selene/runtime/random.h"

namespace selene::io {

struct LinkDirection {
  double delay_s = 1.28;       // one-way light time
  double processing_s = 0.0;   // ground stations, relays, codecs
  double jitter_s = 0.0;       // standard deviation of the extra delay
  double loss = 0.0;           // probability a message is lost, [0, 1)
  void Validate(const char* name) const;
};

struct LinkParams {
  LinkDirection uplink, downlink;
  double image_bandwidth_bps = 0;  // downlink for images, bits/s; 0: unlimited
  double image_max_queue_s = 1.0;  // a frame waiting longer is degraded or dropped
  uint64_t seed = 1;
  double round_trip_s() const {
    return uplink.delay_s + uplink.processing_s + downlink.delay_s + downlink.processing_s;
  }
};

void AddLinkSchema(Schema* schema);  // link.*
LinkParams LinkParamsFromConfig(const Config& config);

template <class T>
class DelayLine {
 public:
  DelayLine(const LinkDirection& d, uint64_t seed) : d_(d), rng_(seed) { d_.Validate("link"); }

  // Returns false when the message is lost.
  bool Send(double t_s, T message) {
    ++sent_;
    if (d_.loss > 0 && rng_.Uniform() < d_.loss) {
      ++lost_;
      return false;
    }
    double arrive = t_s + d_.delay_s + d_.processing_s + (d_.jitter_s > 0 ? std::abs(rng_.Normal()) * d_.jitter_s : 0);
    if (arrive < last_arrival_) arrive = last_arrival_;  // in order
    last_arrival_ = arrive;
    queue_.emplace_back(arrive, std::move(message));
    return true;
  }
  // The next message that has arrived by t_s, oldest first.
  bool Receive(double t_s, T* out, double* arrived_s = nullptr) {
    if (queue_.empty() || queue_.front().first > t_s) return false;
    if (arrived_s) *arrived_s = queue_.front().first;
    *out = std::move(queue_.front().second);
    queue_.pop_front();
    ++delivered_;
    return true;
  }
  size_t in_flight() const { return queue_.size(); }
  int64_t sent() const { return sent_; }
  int64_t lost() const { return lost_; }
  int64_t delivered() const { return delivered_; }

 private:
  LinkDirection d_;
  Random rng_;
  std::deque<std::pair<double, T>> queue_;
  double last_arrival_ = -1e300;
  int64_t sent_ = 0, lost_ = 0, delivered_ = 0;
};

struct LinkImage {
  int64_t id = 0;       // the caller's frame number
  double sent_s = 0;    // when the frame was ready to go
  size_t bytes = 0;
  int degraded = 0;     // times it was re-encoded smaller
  std::string data;     // the encoded image
};

class ImageLink {
 public:
  // degrade: given an image too large for the queue and the largest size
  // that fits (bytes), re-encode it smaller and return true, or false
  // (then the frame is dropped). Null: drop at once.
  using Degrade = std::function<bool(LinkImage* image, size_t fits_bytes)>;
  ImageLink(const LinkParams& p, Degrade degrade = nullptr);

  // Returns false when the frame is dropped (queue too long, or lost).
  bool Send(double t_s, LinkImage image);
  bool Receive(double t_s, LinkImage* out, double* arrived_s = nullptr) { return line_.Receive(t_s, out, arrived_s); }
  int64_t sent() const { return sent_; }
  int64_t dropped() const { return dropped_; }
  int64_t degraded() const { return degraded_; }
  int64_t lost() const { return line_.lost(); }
  double busy_until_s() const { return busy_until_; }

 private:
  LinkParams p_;
  Degrade degrade_;
  DelayLine<LinkImage> line_;
  double busy_until_ = -1e300;
  int64_t sent_ = 0, dropped_ = 0, degraded_ = 0;
};

}  // namespace selene::io
