#include "selene/render/image_metrics.h"

#include <cmath>
#include <numbers>

#include <opencv2/imgproc.hpp>

#include "selene/runtime/check.h"

namespace selene::render {
namespace {

constexpr int kWindow = 11;
constexpr double kSigma = 1.5;

cv::Mat Grey(const Frame& f) {
  cv::Mat g(f.height, f.width, CV_64F);
  for (int y = 0; y < f.height; ++y)
    for (int x = 0; x < f.width; ++x) g.at<double>(y, x) = f.rgb[3 * (static_cast<size_t>(y) * f.width + x)];
  return g;
}

}  // namespace

double Ssim(const Frame& a, const Frame& b) {
  SELENE_THROW_UNLESS(a.width == b.width && a.height == b.height, "SSIM of a {}x{} and a {}x{} frame", a.width,
                      a.height, b.width, b.height);
  SELENE_THROW_UNLESS(a.rgb.size() == 3u * a.width * a.height && b.rgb.size() == a.rgb.size(),
                      "SSIM needs both frames' 8-bit images");
  SELENE_THROW_UNLESS(a.width >= kWindow && a.height >= kWindow, "SSIM of a {}x{} frame: smaller than its {}-pixel window",
                      a.width, a.height, kWindow);
  const cv::Mat x = Grey(a), y = Grey(b);
  const auto blur = [](const cv::Mat& m) {
    cv::Mat out;
    cv::GaussianBlur(m, out, cv::Size(kWindow, kWindow), kSigma, kSigma, cv::BORDER_REFLECT);
    return out;
  };
  const cv::Mat mx = blur(x), my = blur(y);
  const cv::Mat sxx = blur(x.mul(x)) - mx.mul(mx), syy = blur(y.mul(y)) - my.mul(my), sxy = blur(x.mul(y)) - mx.mul(my);
  constexpr double c1 = (0.01 * 255) * (0.01 * 255), c2 = (0.03 * 255) * (0.03 * 255);
  const int r = kWindow / 2;
  double sum = 0;
  int64_t n = 0;
  for (int j = r; j < a.height - r; ++j) {
    for (int i = r; i < a.width - r; ++i) {
      const double ux = mx.at<double>(j, i), uy = my.at<double>(j, i);
      sum += (2 * ux * uy + c1) * (2 * sxy.at<double>(j, i) + c2) /
             ((ux * ux + uy * uy + c1) * (sxx.at<double>(j, i) + syy.at<double>(j, i) + c2));
      ++n;
    }
  }
  return sum / static_cast<double>(n);
}

std::optional<double> HorizonAngleDeg(const Frame& f) {
  SELENE_THROW_UNLESS(f.width > 0 && f.height > 0 && f.position.size() == 3u * f.width * f.height,
                      "the horizon needs the frame's world positions");
  const auto sky = [&](int x, int y) { return std::isnan(f.position[3 * (static_cast<size_t>(y) * f.width + x)]); };
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (int x = 0; x < f.width; ++x) {
    if (!sky(x, 0)) continue;
    int y = 0;
    while (y < f.height && sky(x, y)) ++y;
    if (y == f.height) continue;  // sky all the way down
    const double yc = y - 0.5;  // the boundary between the last sky and the first ground pixel
    sx += x;
    sy += yc;
    sxx += static_cast<double>(x) * x;
    sxy += x * yc;
    ++n;
  }
  if (n < std::max(2, f.width / 5)) return std::nullopt;
  const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);  // rows (down) per column
  return -std::atan(slope) * 180 / std::numbers::pi;
}

}  // namespace selene::render
