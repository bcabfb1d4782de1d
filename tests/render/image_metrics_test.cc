// The predictive display's image figures (selene/render/image_metrics.h)
// against references written here: SSIM as Wang et al. (2004) define it,
// summed window by window, and horizons drawn at known angles.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <functional>
#include <numbers>

#include "selene/render/image_metrics.h"
#include "selene/runtime/check.h"
#include "selene/runtime/random.h"

namespace {

using selene::render::Frame;

Frame GreyFrame(int w, int h, const std::function<double(int, int)>& value) {
  Frame f;
  f.width = w;
  f.height = h;
  f.rgb.resize(3u * w * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const auto v = static_cast<uint8_t>(std::clamp(std::lround(value(x, y)), 0L, 255L));
      for (int c = 0; c < 3; ++c) f.rgb[3 * (static_cast<size_t>(y) * w + x) + c] = v;
    }
  return f;
}

// Wang et al.'s SSIM, eq. (13) with their Gaussian window (11 x 11,
// sigma 1.5, normalised to sum 1), evaluated window by window and averaged
// over the windows that fit inside the image.
double ReferenceSsim(const Frame& a, const Frame& b) {
  double w[11][11], total = 0;
  for (int j = 0; j < 11; ++j)
    for (int i = 0; i < 11; ++i) total += w[j][i] = std::exp(-((i - 5) * (i - 5) + (j - 5) * (j - 5)) / (2 * 1.5 * 1.5));
  const double c1 = std::pow(0.01 * 255, 2), c2 = std::pow(0.03 * 255, 2);
  const auto px = [](const Frame& f, int x, int y) { return static_cast<double>(f.rgb[3 * (static_cast<size_t>(y) * f.width + x)]); };
  double sum = 0;
  int n = 0;
  for (int y = 5; y < a.height - 5; ++y) {
    for (int x = 5; x < a.width - 5; ++x) {
      double mx = 0, my = 0;
      for (int j = 0; j < 11; ++j)
        for (int i = 0; i < 11; ++i) {
          mx += w[j][i] / total * px(a, x + i - 5, y + j - 5);
          my += w[j][i] / total * px(b, x + i - 5, y + j - 5);
        }
      double vx = 0, vy = 0, cxy = 0;
      for (int j = 0; j < 11; ++j)
        for (int i = 0; i < 11; ++i) {
          const double dx = px(a, x + i - 5, y + j - 5) - mx, dy = px(b, x + i - 5, y + j - 5) - my;
          vx += w[j][i] / total * dx * dx;
          vy += w[j][i] / total * dy * dy;
          cxy += w[j][i] / total * dx * dy;
        }
      sum += (2 * mx * my + c1) * (2 * cxy + c2) / ((mx * mx + my * my + c1) * (vx + vy + c2));
      ++n;
    }
  }
  return sum / n;
}

TEST(ImageMetrics, SsimIsWangEtAlsIndex) {
  selene::Random rng(7);
  const auto noise = [&](double amplitude) { return amplitude * (rng.Uniform() - 0.5); };
  const Frame a = GreyFrame(48, 36, [](int x, int y) { return 128 + 60 * std::sin(x / 3.0) * std::cos(y / 5.0); });
  EXPECT_DOUBLE_EQ(selene::render::Ssim(a, a), 1.0);
  const Frame noisy = GreyFrame(48, 36, [&](int x, int y) { return 128 + 60 * std::sin(x / 3.0) * std::cos(y / 5.0) + noise(60); });
  const Frame shifted = GreyFrame(48, 36, [](int x, int y) { return 128 + 60 * std::sin((x + 2) / 3.0) * std::cos(y / 5.0); });
  const Frame darker = GreyFrame(48, 36, [](int x, int y) { return 90 + 40 * std::sin(x / 3.0) * std::cos(y / 5.0); });
  for (const Frame* b : {&noisy, &shifted, &darker}) {
    const double s = selene::render::Ssim(a, *b);
    EXPECT_NEAR(s, ReferenceSsim(a, *b), 1e-9);
    EXPECT_LT(s, 0.99);
    EXPECT_GT(s, -1.0);
  }
  // more noise, less alike
  const Frame noisier = GreyFrame(48, 36, [&](int x, int y) { return 128 + 60 * std::sin(x / 3.0) * std::cos(y / 5.0) + noise(160); });
  EXPECT_LT(selene::render::Ssim(a, noisier), selene::render::Ssim(a, noisy));
  EXPECT_THROW(selene::render::Ssim(a, GreyFrame(47, 36, [](int, int) { return 0.0; })), selene::Error);
  EXPECT_THROW(selene::render::Ssim(GreyFrame(8, 8, [](int, int) { return 0.0; }), GreyFrame(8, 8, [](int, int) { return 0.0; })),
               selene::Error);
}

// A frame whose sky (NaN positions) lies above a straight horizon through
// (w/2, h/2) at `deg` counter-clockwise.
Frame Horizon(int w, int h, double deg) {
  Frame f;
  f.width = w;
  f.height = h;
  f.position.assign(3u * w * h, 0.0f);
  const double t = std::tan(deg * std::numbers::pi / 180);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (y + 0.5 < h / 2.0 - t * (x + 0.5 - w / 2.0)) f.position[3 * (static_cast<size_t>(y) * w + x)] = std::numeric_limits<float>::quiet_NaN();
  return f;
}

TEST(ImageMetrics, HorizonAngleOfDrawnHorizons) {
  for (double deg : {-12.0, -3.0, 0.0, 2.5, 10.0}) {
    const auto a = selene::render::HorizonAngleDeg(Horizon(320, 240, deg));
    ASSERT_TRUE(a.has_value()) << deg;
    EXPECT_NEAR(*a, deg, 0.3) << deg;
  }
  // all ground (the camera looks down): no horizon
  Frame ground = Horizon(320, 240, 0);
  std::fill(ground.position.begin(), ground.position.end(), 1.0f);
  EXPECT_FALSE(selene::render::HorizonAngleDeg(ground).has_value());
  EXPECT_THROW(selene::render::HorizonAngleDeg(Frame{}), selene::Error) << "no positions";
}

}  // namespace
