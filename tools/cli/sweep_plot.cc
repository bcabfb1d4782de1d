#include "cli/sweep_plot.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cli/plot.h"
#include "cli/sweep_stats.h"
#include "selene/runtime/check.h"

namespace selene::cli {
namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
const cv::Scalar kBlack(0, 0, 0), kGrey(215, 215, 215), kBlue(180, 90, 20), kRed(40, 40, 200), kGreen(60, 150, 40);

void PutText(cv::Mat& img, const std::string& text, cv::Point at, double scale, int thickness = 1) {
  cv::putText(img, text, at, kFont, scale, kBlack, thickness, cv::LINE_AA);
}

int TextWidth(const std::string& text, double scale) {
  int base = 0;
  return cv::getTextSize(text, kFont, scale, 1, &base).width;
}

void Write(const std::filesystem::path& png, const cv::Mat& img) {
  SELENE_THROW_UNLESS(cv::imwrite(png.string(), img), "{}: cannot write the plot", png.string());
}

}  // namespace

void WriteTornado(const std::filesystem::path& png, const std::string& title, const std::vector<std::string>& labels,
                  const std::vector<std::optional<double>>& r) {
  SELENE_DEMAND(labels.size() == r.size());
  constexpr int kW = 900, kRow = 34, kTop = 70, kBottom = 50, kRight = 70;
  const int h = kTop + kBottom + kRow * std::max<int>(1, static_cast<int>(labels.size()));
  int left = 120;
  for (const auto& l : labels) left = std::max(left, TextWidth(l, 0.45) + 20);
  left = std::min(left, kW / 2);
  cv::Mat img(h, kW, CV_8UC3, cv::Scalar(255, 255, 255));
  PutText(img, title, {20, 32}, 0.65, 2);
  PutText(img, "Pearson correlation with the parameter", {20, 56}, 0.45);
  const auto px = [&](double v) { return static_cast<int>(std::lround(left + (v + 1) / 2 * (kW - left - kRight))); };
  for (double v = -1; v <= 1.0001; v += 0.5) {
    cv::line(img, {px(v), kTop - 5}, {px(v), h - kBottom}, kGrey, 1);
    const std::string t = fmt::format("{:.1f}", v);
    PutText(img, t, {px(v) - TextWidth(t, 0.45) / 2, h - kBottom + 20}, 0.45);
  }
  cv::line(img, {px(0), kTop - 5}, {px(0), h - kBottom}, kBlack, 1);
  // largest magnitude first
  std::vector<size_t> order(labels.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return std::abs(r[a].value_or(0)) > std::abs(r[b].value_or(0));
  });
  for (size_t row = 0; row < order.size(); ++row) {
    const size_t k = order[row];
    const int y = kTop + static_cast<int>(row) * kRow;
    PutText(img, labels[k], {left - 10 - TextWidth(labels[k], 0.45), y + kRow / 2 + 5}, 0.45);
    if (!r[k]) {
      PutText(img, "n/a", {px(0) + 6, y + kRow / 2 + 5}, 0.45);
      continue;
    }
    const int a = std::min(px(0), px(*r[k])), b = std::max(px(0), px(*r[k]));
    cv::rectangle(img, {a, y + 6}, {std::max(b, a + 1), y + kRow - 6}, *r[k] >= 0 ? kBlue : kRed, cv::FILLED);
    const std::string t = fmt::format("{:+.2f}", *r[k]);
    PutText(img, t, {*r[k] >= 0 ? b + 6 : a - 6 - TextWidth(t, 0.45), y + kRow / 2 + 5}, 0.45);
  }
  Write(png, img);
}

void WriteScatter(const std::filesystem::path& png, const std::string& title, const std::string& x_label,
                  const std::string& y_label, const std::vector<double>& x, const std::vector<double>& y) {
  SELENE_DEMAND(x.size() == y.size());
  constexpr int kW = 900, kH = 560, kLeft = 100, kRight = 30, kTop = 50, kBottom = 70;
  cv::Mat img(kH, kW, CV_8UC3, cv::Scalar(255, 255, 255));
  // long keys: the title in the font size that fits
  const double title_scale = std::min(0.65, 0.65 * (kW - 20) / std::max(1, TextWidth(title, 0.65)));
  PutText(img, title, {10, 28}, title_scale, 2);
  PutText(img, x_label, {kW / 2 - TextWidth(x_label, 0.55) / 2, kH - 20}, 0.55);
  if (x.empty()) {
    PutText(img, "no values", {kW / 2 - 50, kH / 2}, 0.8);
    Write(png, img);
    return;
  }
  const auto range = [](const std::vector<double>& v) {
    double a = *std::min_element(v.begin(), v.end()), b = *std::max_element(v.begin(), v.end());
    const double pad = b > a ? 0.05 * (b - a) : std::max(1e-9, 0.01 * std::abs(a));
    return std::pair<double, double>(a - pad, b + pad);
  };
  const auto [x0, x1] = range(x);
  const auto [y0, y1] = range(y);
  const auto px = [&](double v) { return static_cast<int>(std::lround(kLeft + (v - x0) / (x1 - x0) * (kW - kLeft - kRight))); };
  const auto py = [&](double v) { return static_cast<int>(std::lround(kH - kBottom - (v - y0) / (y1 - y0) * (kH - kTop - kBottom))); };
  const double xs = NiceStep(x1 - x0, 8), ys = NiceStep(y1 - y0, 6);
  for (double v = std::ceil(x0 / xs) * xs; v <= x1 + 1e-9 * xs; v += xs) {
    cv::line(img, {px(v), kTop}, {px(v), kH - kBottom}, kGrey, 1);
    const std::string t = TickLabel(v, xs);
    PutText(img, t, {px(v) - TextWidth(t, 0.45) / 2, kH - kBottom + 22}, 0.45);
  }
  for (double v = std::ceil(y0 / ys) * ys; v <= y1 + 1e-9 * ys; v += ys) {
    cv::line(img, {kLeft, py(v)}, {kW - kRight, py(v)}, kGrey, 1);
    const std::string t = TickLabel(v, ys);
    PutText(img, t, {kLeft - 8 - TextWidth(t, 0.45), py(v) + 5}, 0.45);
  }
  cv::rectangle(img, {kLeft, kTop}, {kW - kRight, kH - kBottom}, kBlack, 1);
  for (size_t k = 0; k < x.size(); ++k) cv::circle(img, {px(x[k]), py(y[k])}, 4, kBlue, cv::FILLED, cv::LINE_AA);
  // the least-squares line y = a + b x
  double mx = 0, my = 0;
  for (size_t k = 0; k < x.size(); ++k) mx += x[k], my += y[k];
  mx /= static_cast<double>(x.size());
  my /= static_cast<double>(y.size());
  double sxy = 0, sxx = 0;
  for (size_t k = 0; k < x.size(); ++k) sxy += (x[k] - mx) * (y[k] - my), sxx += (x[k] - mx) * (x[k] - mx);
  if (x.size() >= 2 && sxx > 0) {
    const double b = sxy / sxx, a = my - b * mx;
    cv::Mat clip = img(cv::Rect(kLeft, kTop, kW - kLeft - kRight, kH - kTop - kBottom));
    cv::line(clip, {px(x0) - kLeft, py(a + b * x0) - kTop}, {px(x1) - kLeft, py(a + b * x1) - kTop}, kRed, 2,
             cv::LINE_AA);
    PutText(img, fmt::format("least squares: slope {:.4g} per unit of the parameter", b), {kLeft, kTop - 4}, 0.45);
  }
  // the y label, turned
  cv::Mat label(30, 360, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::putText(label, y_label, {5, 22}, kFont, 0.55, kBlack, 1, cv::LINE_AA);
  cv::Mat turned;
  cv::rotate(label, turned, cv::ROTATE_90_COUNTERCLOCKWISE);
  const int h = std::min(turned.rows, kH - kTop - kBottom);
  turned(cv::Rect(0, turned.rows - h, turned.cols, h)).copyTo(img(cv::Rect(2, kTop, turned.cols, h)));
  Write(png, img);
}

}  // namespace selene::cli
