#include "selene/io/link.h"

#include <algorithm>
#include <cmath>

namespace selene::io {

void LinkDirection::Validate(const char* name) const {
  SELENE_THROW_UNLESS(delay_s >= 0 && delay_s <= 3600, "{}: delay {} s must lie in [0, 3600]", name, delay_s);
  SELENE_THROW_UNLESS(processing_s >= 0 && processing_s <= 3600, "{}: processing {} s must lie in [0, 3600]", name,
                      processing_s);
  SELENE_THROW_UNLESS(jitter_s >= 0 && jitter_s <= 60, "{}: jitter {} s must lie in [0, 60]", name, jitter_s);
  SELENE_THROW_UNLESS(loss >= 0 && loss < 1, "{}: loss {} must lie in [0, 1)", name, loss);
}

void AddLinkSchema(Schema* s) {
  s->AddDouble("link.uplink_delay_s", 1.28, 0, 3600, "s", "operator -> rover delay (Earth-Moon light time 1.28 s)");
  s->AddDouble("link.downlink_delay_s", 1.28, 0, 3600, "s", "rover -> operator delay");
  s->AddDouble("link.processing_s", 0, 0, 3600, "s", "added each way (ground stations, relays, codecs)");
  s->AddDouble("link.jitter_s", 0, 0, 60, "s", "standard deviation of the extra delay, each way");
  s->AddDouble("link.uplink_loss", 0, 0, 0.999, "", "probability a command is lost");
  s->AddDouble("link.downlink_loss", 0, 0, 0.999, "", "probability a telemetry message or image is lost");
  s->AddDouble("link.image_bandwidth_kbps", 0, 0, 1e6, "kbit/s", "image downlink bandwidth (0: unlimited)");
  s->AddDouble("link.image_max_queue_s", 1.0, 0, 60, "s", "a frame that would wait longer is degraded or dropped");
}

LinkParams LinkParamsFromConfig(const Config& c) {
  LinkParams p;
  p.uplink.delay_s = c.GetDouble("link.uplink_delay_s");
  p.downlink.delay_s = c.GetDouble("link.downlink_delay_s");
  p.uplink.processing_s = p.downlink.processing_s = c.GetDouble("link.processing_s");
  p.uplink.jitter_s = p.downlink.jitter_s = c.GetDouble("link.jitter_s");
  p.uplink.loss = c.GetDouble("link.uplink_loss");
  p.downlink.loss = c.GetDouble("link.downlink_loss");
  p.image_bandwidth_bps = c.GetDouble("link.image_bandwidth_kbps") * 1e3;
  p.image_max_queue_s = c.GetDouble("link.image_max_queue_s");
  p.seed = static_cast<uint64_t>(c.GetInt("seed"));
  return p;
}

ImageLink::ImageLink(const LinkParams& p, Degrade degrade)
    : p_(p), degrade_(std::move(degrade)), line_(p.downlink, p.seed ^ 0x1a2b3c4d5e6f7081ULL) {
  SELENE_THROW_UNLESS(p.image_bandwidth_bps >= 0, "link: image bandwidth {} bit/s must be >= 0", p.image_bandwidth_bps);
  SELENE_THROW_UNLESS(p.image_max_queue_s >= 0, "link: image queue limit {} s must be >= 0", p.image_max_queue_s);
}

bool ImageLink::Send(double t_s, LinkImage image) {
  ++sent_;
  double depart = t_s;
  if (p_.image_bandwidth_bps > 0) {
    const double start = std::max(t_s, busy_until_);
    const double wait_budget = p_.image_max_queue_s - (start - t_s);  // transmission time left within the limit
    double tx = 8.0 * static_cast<double>(image.data.size()) / p_.image_bandwidth_bps;
    if (tx > wait_budget) {
      const size_t fits =
          wait_budget > 0 ? static_cast<size_t>(std::floor(wait_budget * p_.image_bandwidth_bps / 8.0)) : 0;
      if (fits == 0 || !degrade_ || !degrade_(&image, fits) || image.data.size() > fits) {
        ++dropped_;
        return false;
      }
      ++image.degraded;
      ++degraded_;
      tx = 8.0 * static_cast<double>(image.data.size()) / p_.image_bandwidth_bps;
    }
    busy_until_ = start + tx;
    depart = busy_until_;
  }
  image.bytes = image.data.size();
  image.sent_s = t_s;
  if (!line_.Send(depart, std::move(image))) return false;
  return true;
}

}  // namespace selene::io
