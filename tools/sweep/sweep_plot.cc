#include "sweep/sweep_plot.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "report/plot.h"
#include "report/plot_frame.h"
#include "sweep/sweep_stats.h"
#include "selene/runtime/check.h"

namespace selene::sweep {

void WriteTornado(const std::filesystem::path& png, const std::string& title, const std::vector<std::string>& labels,
                  const std::vector<std::optional<double>>& r) {
  SELENE_DEMAND(labels.size() == r.size());
  constexpr int kW = 900, kRow = 34, kTop = 70, kBottom = 50, kRight = 70;
  const int h = kTop + kBottom + kRow * std::max<int>(1, static_cast<int>(labels.size()));
  int left = 120;
  for (const auto& l : labels) left = std::max(left, report::TextWidth(l, 0.45) + 20);
  left = std::min(left, kW / 2);
  cv::Mat img(h, kW, CV_8UC3, cv::Scalar(255, 255, 255));
  report::PutText(img, title, {20, 32}, 0.65, 2);
  report::PutText(img, "Pearson correlation with the parameter", {20, 56}, 0.45);
  const auto px = [&](double v) { return static_cast<int>(std::lround(left + (v + 1) / 2 * (kW - left - kRight))); };
  for (double v = -1; v <= 1.0001; v += 0.5) {
    cv::line(img, {px(v), kTop - 5}, {px(v), h - kBottom}, report::kPlotGrey, 1);
    const std::string t = fmt::format("{:.1f}", v);
    report::PutText(img, t, {px(v) - report::TextWidth(t, 0.45) / 2, h - kBottom + 20}, 0.45);
  }
  cv::line(img, {px(0), kTop - 5}, {px(0), h - kBottom}, report::kPlotBlack, 1);
  // largest magnitude first
  std::vector<size_t> order(labels.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return std::abs(r[a].value_or(0)) > std::abs(r[b].value_or(0));
  });
  for (size_t row = 0; row < order.size(); ++row) {
    const size_t k = order[row];
    const int y = kTop + static_cast<int>(row) * kRow;
    report::PutText(img, labels[k], {left - 10 - report::TextWidth(labels[k], 0.45), y + kRow / 2 + 5}, 0.45);
    if (!r[k]) {
      report::PutText(img, "n/a", {px(0) + 6, y + kRow / 2 + 5}, 0.45);
      continue;
    }
    const int a = std::min(px(0), px(*r[k])), b = std::max(px(0), px(*r[k]));
    cv::rectangle(img, {a, y + 6}, {std::max(b, a + 1), y + kRow - 6}, *r[k] >= 0 ? report::kPlotBlue : report::kPlotRed, cv::FILLED);
    const std::string t = fmt::format("{:+.2f}", *r[k]);
    report::PutText(img, t, {*r[k] >= 0 ? b + 6 : a - 6 - report::TextWidth(t, 0.45), y + kRow / 2 + 5}, 0.45);
  }
  report::WritePng(png, img);
}

void WriteScatter(const std::filesystem::path& png, const std::string& title, const std::string& x_label,
                  const std::string& y_label, const std::vector<double>& x, const std::vector<double>& y) {
  SELENE_DEMAND(x.size() == y.size());
  const auto range = [](const std::vector<double>& v) {
    if (v.empty()) return std::pair<double, double>(0, 1);
    double a = *std::min_element(v.begin(), v.end()), b = *std::max_element(v.begin(), v.end());
    const double pad = b > a ? 0.05 * (b - a) : std::max(1e-9, 0.01 * std::abs(a));
    return std::pair<double, double>(a - pad, b + pad);
  };
  const auto [x0, x1] = range(x);
  const auto [y0, y1] = range(y);
  report::PlotFrame f(x0, x1, y0, y1);
  f.Title(title);
  f.XLabel(x_label);
  f.YLabel(y_label);
  if (x.empty()) {
    report::PutText(f.image(), "no values", {report::PlotFrame::kW / 2 - 50, report::PlotFrame::kH / 2}, 0.8);
    f.Write(png);
    return;
  }
  f.XTicks(/*grid=*/true);
  f.YTicks();
  f.Box();
  for (size_t k = 0; k < x.size(); ++k) cv::circle(f.image(), {f.X(x[k]), f.Y(y[k])}, 4, report::kPlotBlue, cv::FILLED, cv::LINE_AA);
  // the least-squares line y = a + b x
  double mx = 0, my = 0;
  for (size_t k = 0; k < x.size(); ++k) mx += x[k], my += y[k];
  mx /= static_cast<double>(x.size());
  my /= static_cast<double>(y.size());
  double sxy = 0, sxx = 0;
  for (size_t k = 0; k < x.size(); ++k) sxy += (x[k] - mx) * (y[k] - my), sxx += (x[k] - mx) * (x[k] - mx);
  if (x.size() >= 2 && sxx > 0) {
    const double b = sxy / sxx, a = my - b * mx;
    const cv::Point o(report::PlotFrame::kLeft, report::PlotFrame::kTop);
    cv::Mat inside = f.Inside();
    cv::line(inside, cv::Point(f.X(x0), f.Y(a + b * x0)) - o, cv::Point(f.X(x1), f.Y(a + b * x1)) - o, report::kPlotRed, 2,
             cv::LINE_AA);
    report::PutText(f.image(), fmt::format("least squares: slope {:.4g} per unit of the parameter", b),
            {10, report::PlotFrame::kH - 6}, 0.45);  // bottom left, under the axis
  }
  f.Write(png);
}

}  // namespace selene::sweep
