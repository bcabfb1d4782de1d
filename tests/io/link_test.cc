// The Earth–Moon link model: delays, jitter, loss, order, bandwidth.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "selene/io/link.h"

namespace selene::io {
namespace {

TEST(DelayLine, DeliversAfterTheDelayInOrder) {
  LinkDirection d;
  d.delay_s = 1.28;
  d.processing_s = 0.02;
  DelayLine<int> line(d, 1);
  for (int k = 0; k < 10; ++k) ASSERT_TRUE(line.Send(0.1 * k, k));
  int got = -1;
  double at = 0;
  EXPECT_FALSE(line.Receive(1.299, &got));
  ASSERT_TRUE(line.Receive(1.30, &got, &at));
  EXPECT_EQ(got, 0);
  EXPECT_DOUBLE_EQ(at, 1.30);
  for (int k = 1; k < 10; ++k) {
    ASSERT_TRUE(line.Receive(10, &got, &at));
    EXPECT_EQ(got, k);
    EXPECT_NEAR(at, 0.1 * k + 1.30, 1e-12);
  }
  EXPECT_FALSE(line.Receive(100, &got));
  EXPECT_EQ(line.delivered(), 10);
}

TEST(DelayLine, JitterNeverBeatsLightTimeNorReorders) {
  LinkDirection d;
  d.delay_s = 1.28;
  d.jitter_s = 0.2;
  DelayLine<int> line(d, 7);
  for (int k = 0; k < 2000; ++k) line.Send(0.01 * k, k);
  int got = 0, expect = 0;
  double at = 0, last = 0, extra = 0;
  while (line.Receive(1e9, &got, &at)) {
    EXPECT_EQ(got, expect);
    EXPECT_GE(at, 0.01 * got + 1.28 - 1e-12);
    EXPECT_GE(at, last);
    extra += at - (0.01 * got + 1.28);
    last = at;
    ++expect;
  }
  EXPECT_EQ(expect, 2000);
  // a half-normal of sigma 0.2 s has mean 0.16 s; order keeps some later, so at least that
  EXPECT_GT(extra / 2000, 0.15);
}

TEST(DelayLine, LossIsSeededAndAtItsRate) {
  LinkDirection d;
  d.loss = 0.1;
  DelayLine<int> a(d, 3), b(d, 3), c(d, 4);
  std::string pa, pb, pc;
  for (int k = 0; k < 10000; ++k) {
    pa += a.Send(k, k) ? '1' : '0';
    pb += b.Send(k, k) ? '1' : '0';
    pc += c.Send(k, k) ? '1' : '0';
  }
  EXPECT_EQ(pa, pb);
  EXPECT_NE(pa, pc);
  EXPECT_NEAR(a.lost() / 10000.0, 0.1, 0.01);
}

TEST(DelayLine, BadParametersAreClearErrors) {
  LinkDirection d;
  d.loss = 1.0;
  EXPECT_THROW(DelayLine<int>(d, 1), Error);
  d.loss = 0;
  d.delay_s = -1;
  try {
    DelayLine<int> line(d, 1);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("delay -1 s"), std::string::npos) << e.what();
  }
}

TEST(ImageLink, FramesFitTheBandwidthOrAreDegradedOrDropped) {
  LinkParams p;
  p.downlink.delay_s = 1.28;
  p.image_bandwidth_bps = 800e3;  // 100 kB/s
  p.image_max_queue_s = 0.5;
  int offered = 0;
  ImageLink link(p, [&](LinkImage* im, size_t fits) {
    ++offered;
    if (fits < 10000) return false;  // below this the encoder cannot go
    im->data.resize(fits);            // "re-encoded" to the size that fits
    return true;
  });
  // 10 frames a second of 20 kB: 0.2 s of link each, so 2 s of link per second
  int sent = 0;
  for (int k = 0; k < 50; ++k) sent += link.Send(0.1 * k, LinkImage{k, 0, 0, 0, std::string(20000, 'x')});
  EXPECT_EQ(link.sent(), 50);
  EXPECT_GT(link.dropped(), 0);
  EXPECT_GT(link.degraded(), 0);
  EXPECT_EQ(sent, 50 - link.dropped());
  // what goes through never exceeds the bandwidth, and arrives after light time
  LinkImage im;
  double at = 0, bytes = 0, first = -1, last = 0;
  while (link.Receive(1e9, &im, &at)) {
    EXPECT_GE(at, im.sent_s + 1.28);
    EXPECT_LE(at - im.sent_s - 1.28, p.image_max_queue_s + 8.0 * im.bytes / p.image_bandwidth_bps + 1e-9);
    if (first < 0) first = at;
    last = at;
    bytes += static_cast<double>(im.bytes);
  }
  EXPECT_LE(8.0 * bytes, p.image_bandwidth_bps * (last - first + 0.2) + 1);
  // unlimited: nothing dropped
  LinkParams open;
  ImageLink free_link(open);
  for (int k = 0; k < 50; ++k) EXPECT_TRUE(free_link.Send(0.1 * k, LinkImage{k, 0, 0, 0, std::string(20000, 'x')}));
}

}  // namespace
}  // namespace selene::io
