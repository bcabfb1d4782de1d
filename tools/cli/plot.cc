#include "cli/plot.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "selene/runtime/check.h"

namespace selene::cli {
namespace {

// A round tick step giving about n ticks over span (1, 2 or 5 x 10^k).
double NiceStep(double span, int n) {
  const double raw = span / n, mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  return (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10) * mag;
}

std::string TickLabel(double v, double step) {
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step))));
  return fmt::format("{:.{}f}", v, decimals);
}

}  // namespace

void WriteLinePlot(const std::filesystem::path& png, const std::string& title, const std::string& x_label,
                   const std::string& y_label, const std::vector<double>& x, const std::vector<double>& y) {
  SELENE_DEMAND(x.size() == y.size());
  constexpr int kW = 900, kH = 560, kLeft = 100, kRight = 30, kTop = 50, kBottom = 70;
  cv::Mat img(kH, kW, CV_8UC3, cv::Scalar(255, 255, 255));
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  if (!x.empty()) {
    x0 = *std::min_element(x.begin(), x.end());
    x1 = *std::max_element(x.begin(), x.end());
    y0 = std::min(0.0, *std::min_element(y.begin(), y.end()));
    y1 = *std::max_element(y.begin(), y.end());
  }
  if (x1 <= x0) x1 = x0 + 1;
  if (y1 <= y0) y1 = y0 + 1;
  y1 += 0.05 * (y1 - y0);
  const auto px = [&](double v) { return kLeft + (v - x0) / (x1 - x0) * (kW - kLeft - kRight); };
  const auto py = [&](double v) { return kH - kBottom - (v - y0) / (y1 - y0) * (kH - kTop - kBottom); };
  const cv::Scalar black(0, 0, 0), grey(215, 215, 215), blue(180, 90, 20);
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  // grid and ticks
  const double xs = NiceStep(x1 - x0, 8), ys = NiceStep(y1 - y0, 6);
  for (double v = std::ceil(x0 / xs) * xs; v <= x1 + 1e-9 * xs; v += xs) {
    const int X = static_cast<int>(std::lround(px(v)));
    cv::line(img, {X, kTop}, {X, kH - kBottom}, grey, 1);
    cv::putText(img, TickLabel(v, xs), {X - 18, kH - kBottom + 22}, font, 0.45, black, 1, cv::LINE_AA);
  }
  for (double v = std::ceil(y0 / ys) * ys; v <= y1 + 1e-9 * ys; v += ys) {
    const int Y = static_cast<int>(std::lround(py(v)));
    cv::line(img, {kLeft, Y}, {kW - kRight, Y}, grey, 1);
    const std::string text = TickLabel(v, ys);
    int base = 0;
    const cv::Size size = cv::getTextSize(text, font, 0.45, 1, &base);
    cv::putText(img, text, {kLeft - 6 - size.width, Y + 5}, font, 0.45, black, 1, cv::LINE_AA);
  }
  cv::rectangle(img, {kLeft, kTop}, {kW - kRight, kH - kBottom}, black, 1);
  // the series
  std::vector<cv::Point> pts;
  pts.reserve(x.size());
  for (size_t k = 0; k < x.size(); ++k)
    pts.emplace_back(static_cast<int>(std::lround(px(x[k]))), static_cast<int>(std::lround(py(y[k]))));
  if (pts.size() >= 2) cv::polylines(img, pts, false, blue, 2, cv::LINE_AA);
  cv::putText(img, title, {kLeft, 32}, font, 0.7, black, 2, cv::LINE_AA);
  cv::putText(img, x_label, {kW / 2 - 40, kH - 20}, font, 0.55, black, 1, cv::LINE_AA);
  cv::Mat label(30, 300, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::putText(label, y_label, {5, 22}, font, 0.55, black, 1, cv::LINE_AA);
  cv::Mat rotated;
  cv::rotate(label, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
  const int h = std::min(rotated.rows, kH - kTop - kBottom);
  rotated(cv::Rect(0, rotated.rows - h, rotated.cols, h)).copyTo(img(cv::Rect(2, kTop, rotated.cols, h)));
  SELENE_THROW_UNLESS(cv::imwrite(png.string(), img), "{}: cannot write the plot", png.string());
}

}  // namespace selene::cli
