#include "cli/plot.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "selene/runtime/check.h"

namespace selene::cli {

double NiceStep(double span, int n) {
  const double raw = span / n, mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  return (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10) * mag;
}

std::string TickLabel(double v, double step) {
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step))));
  return fmt::format("{:.{}f}", std::abs(v) < 1e-12 * step ? 0.0 : v, decimals);  // no "-0.0"
}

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

namespace selene::cli {

void WriteHistogram(const std::filesystem::path& png, const std::string& title, const std::string& x_label,
                    const std::vector<double>& values, int bins, const std::optional<HistogramMarks>& marks,
                    const std::string& counted_as) {
  std::vector<double> finite;
  finite.reserve(values.size());
  for (const double v : values)
    if (std::isfinite(v)) finite.push_back(v);
  if (bins <= 0)
    bins = std::clamp(static_cast<int>(std::lround(std::sqrt(static_cast<double>(finite.size())))), 5, 40);
  const double per_sample = counted_as.empty() ? 1.0 / static_cast<double>(std::max<size_t>(1, finite.size())) : 1.0;
  double lo = 0, hi = 1;
  if (!finite.empty()) {
    lo = *std::min_element(finite.begin(), finite.end());
    hi = *std::max_element(finite.begin(), finite.end());
  }
  if (hi <= lo) {
    // one value: a bin of its own, centred
    const double d = std::max(1e-3, std::abs(lo) * 0.1);
    lo -= d;
    hi = lo + 2 * d;
  }
  std::vector<double> frac(bins, 0.0);
  for (const double v : finite) {
    const int b = std::clamp(static_cast<int>((v - lo) / (hi - lo) * bins), 0, bins - 1);
    frac[b] += per_sample;
  }
  constexpr int kW = 900, kH = 560, kLeft = 100, kRight = 30, kTop = 50, kBottom = 70;
  cv::Mat img(kH, kW, CV_8UC3, cv::Scalar(255, 255, 255));
  const double y1 = std::max(1e-9, *std::max_element(frac.begin(), frac.end())) * 1.05;
  const auto px = [&](double v) { return kLeft + (v - lo) / (hi - lo) * (kW - kLeft - kRight); };
  const auto py = [&](double v) { return kH - kBottom - v / y1 * (kH - kTop - kBottom); };
  const cv::Scalar black(0, 0, 0), grey(215, 215, 215), bar(180, 90, 20);
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  const double xs = NiceStep(hi - lo, 8), ys = NiceStep(y1, 6);
  for (double v = std::ceil(lo / xs) * xs; v <= hi + 1e-9 * xs; v += xs) {
    const int X = static_cast<int>(std::lround(px(v)));
    cv::line(img, {X, kH - kBottom}, {X, kH - kBottom + 5}, black, 1);
    cv::putText(img, TickLabel(v, xs), {X - 18, kH - kBottom + 22}, font, 0.45, black, 1, cv::LINE_AA);
  }
  for (double v = 0; v <= y1 + 1e-9 * ys; v += ys) {
    const int Y = static_cast<int>(std::lround(py(v)));
    cv::line(img, {kLeft, Y}, {kW - kRight, Y}, grey, 1);
    const std::string text = TickLabel(v, ys);
    int base = 0;
    const cv::Size size = cv::getTextSize(text, font, 0.45, 1, &base);
    cv::putText(img, text, {kLeft - 6 - size.width, Y + 5}, font, 0.45, black, 1, cv::LINE_AA);
  }
  for (int b = 0; b < bins; ++b) {
    if (frac[b] <= 0) continue;
    const cv::Point p0(static_cast<int>(std::lround(px(lo + (hi - lo) * b / bins))) + 1,
                       static_cast<int>(std::lround(py(frac[b]))));
    const cv::Point p1(static_cast<int>(std::lround(px(lo + (hi - lo) * (b + 1) / bins))) - 1, kH - kBottom);
    cv::rectangle(img, p0, p1, bar, cv::FILLED);
  }
  if (marks && !finite.empty()) {
    const auto x = [&](double v) { return static_cast<int>(std::lround(px(std::clamp(v, lo, hi)))); };
    cv::line(img, {x(marks->mean), kTop}, {x(marks->mean), kH - kBottom}, cv::Scalar(40, 40, 200), 2, cv::LINE_AA);
    for (const double q : {marks->p5, marks->p95})
      for (int y = kTop; y < kH - kBottom; y += 12) cv::line(img, {x(q), y}, {x(q), y + 6}, cv::Scalar(60, 150, 40), 2);
    const std::string legend =
        fmt::format("mean {:.5g} (red)   p5 {:.5g}  p95 {:.5g} (green)", marks->mean, marks->p5, marks->p95);
    cv::putText(img, legend, {kLeft + 90, kTop - 12}, font, 0.45, black, 1, cv::LINE_AA);
  }
  cv::rectangle(img, {kLeft, kTop}, {kW - kRight, kH - kBottom}, black, 1);
  {
    // a long title is scaled to fit
    int base = 0;
    const int width = cv::getTextSize(title, font, 0.7, 2, &base).width;
    cv::putText(img, title, {kLeft, 32}, font, std::min(0.7, 0.7 * (kW - kLeft - 10) / std::max(1, width)), black, 2,
                cv::LINE_AA);
  }
  {
    // the sample count inside the frame, top right (clear of a long title)
    const std::string n = fmt::format("{} samples", finite.size());
    int base = 0;
    const cv::Size size = cv::getTextSize(n, font, 0.5, 1, &base);
    cv::putText(img, n, {kW - kRight - 8 - size.width, kTop + 20}, font, 0.5, black, 1, cv::LINE_AA);
  }
  if (finite.empty())
    cv::putText(img, "no samples", {kW / 2 - 60, kH / 2}, font, 0.8, black, 2, cv::LINE_AA);
  cv::putText(img, x_label, {kW / 2 - 60, kH - 20}, font, 0.55, black, 1, cv::LINE_AA);
  cv::putText(img, counted_as.empty() ? "fraction" : counted_as, {8, kTop - 12}, font, 0.5, black, 1, cv::LINE_AA);
  SELENE_THROW_UNLESS(cv::imwrite(png.string(), img), "{}: cannot write the plot", png.string());
}

void WritePlanView(const std::filesystem::path& png, const PlanView& v) {
  SELENE_DEMAND(v.x.size() == v.y.size() && (v.ok.empty() || v.ok.size() == v.x.size()));
  constexpr int kMap = 1000, kTop = 50, kBottom = 40, kMargin = 20;
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  const cv::Scalar black(0, 0, 0), green(40, 170, 40), red(40, 40, 220), blue(180, 90, 20);
  cv::Mat map;
  // world -> map pixel
  double sx = 1, ox = 0, oy = 0;  // pixel = ((x - ox) * sx, (oy - y) * sx)
  if (!v.background.empty()) {
    SELENE_DEMAND(v.background.size() == static_cast<size_t>(v.background_width) * v.background_height * 3);
    cv::Mat bg(v.background_height, v.background_width, CV_8UC3, const_cast<uint8_t*>(v.background.data()));
    cv::Mat bgr;
    cv::cvtColor(bg, bgr, cv::COLOR_RGB2BGR);
    const double f = static_cast<double>(kMap) / std::max(bg.cols, bg.rows);
    cv::resize(bgr, map, {}, f, f, f < 1 ? cv::INTER_AREA : cv::INTER_NEAREST);
    // posts: pixel centres of the background, row 0 the northernmost post
    const double post_px = static_cast<double>(map.cols) / v.geometry.width;  // pixels per post
    sx = post_px / v.geometry.spacing_x;
    ox = v.geometry.origin_x - 0.5 * v.geometry.spacing_x;
    oy = v.geometry.Y(v.geometry.height - 1) + 0.5 * v.geometry.spacing_y;
  } else {
    double x0 = 0, x1 = 1, y0 = 0, y1 = 1;
    if (!v.x.empty()) {
      x0 = *std::min_element(v.x.begin(), v.x.end());
      x1 = *std::max_element(v.x.begin(), v.x.end());
      y0 = *std::min_element(v.y.begin(), v.y.end());
      y1 = *std::max_element(v.y.begin(), v.y.end());
    }
    for (const auto& m : v.marks) {
      x0 = std::min(x0, m.x), x1 = std::max(x1, m.x), y0 = std::min(y0, m.y), y1 = std::max(y1, m.y);
    }
    const double span = std::max({x1 - x0, y1 - y0, 1.0}) * 1.1;
    sx = kMap / span;
    ox = 0.5 * (x0 + x1) - 0.5 * span;
    oy = 0.5 * (y0 + y1) + 0.5 * span;
    map = cv::Mat(kMap, kMap, CV_8UC3, cv::Scalar(255, 255, 255));
  }
  const auto P = [&](double x, double y) {
    return cv::Point(static_cast<int>(std::lround((x - ox) * sx)), static_cast<int>(std::lround((oy - y) * sx)));
  };
  for (size_t k = 1; k < v.x.size(); ++k) {
    const cv::Scalar c = v.ok.empty() ? blue : v.ok[k] ? green : red;
    cv::line(map, P(v.x[k - 1], v.y[k - 1]), P(v.x[k], v.y[k]), c, 2, cv::LINE_AA);
  }
  // marks at one spot share one label ("0, 14, base")
  std::vector<std::pair<cv::Point, std::string>> spots;
  for (const auto& m : v.marks) {
    const cv::Point p = P(m.x, m.y);
    auto it = std::find_if(spots.begin(), spots.end(), [&](const auto& s) {
      return std::abs(s.first.x - p.x) <= 2 && std::abs(s.first.y - p.y) <= 2;
    });
    if (it == spots.end()) {
      spots.emplace_back(p, m.label);
    } else {
      it->second += ", " + m.label;
    }
  }
  for (const auto& [p, label] : spots) {
    cv::circle(map, p, 6, black, 2, cv::LINE_AA);
    cv::circle(map, p, 4, cv::Scalar(0, 220, 255), cv::FILLED, cv::LINE_AA);
    cv::putText(map, label, p + cv::Point(8, -6), font, 0.5, black, 2, cv::LINE_AA);
    cv::putText(map, label, p + cv::Point(8, -6), font, 0.5, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  }
  if (!v.x.empty()) cv::drawMarker(map, P(v.x.front(), v.y.front()), black, cv::MARKER_TRIANGLE_UP, 14, 2);
  cv::Mat img(map.rows + kTop + kBottom, map.cols + 2 * kMargin, CV_8UC3, cv::Scalar(255, 255, 255));
  map.copyTo(img(cv::Rect(kMargin, kTop, map.cols, map.rows)));
  cv::putText(img, v.title, {kMargin, 32}, font, 0.7, black, 2, cv::LINE_AA);
  // scale bar: a round length near a fifth of the map
  const double bar_m = NiceStep(map.cols / sx, 5);
  const int bar_px = static_cast<int>(std::lround(bar_m * sx));
  const int by = kTop + map.rows + 22;
  cv::line(img, {kMargin, by}, {kMargin + bar_px, by}, black, 3);
  cv::putText(img, bar_m >= 1000 ? fmt::format("{:g} km", bar_m / 1000) : fmt::format("{:g} m", bar_m),
              {kMargin + bar_px + 8, by + 5}, font, 0.5, black, 1, cv::LINE_AA);
  int lx = kMargin + bar_px + 120;
  const auto legend = [&](const cv::Scalar& c, const std::string& text) {
    if (text.empty()) return;
    cv::line(img, {lx, by}, {lx + 30, by}, c, 3);
    cv::putText(img, text, {lx + 36, by + 5}, font, 0.5, black, 1, cv::LINE_AA);
    lx += 60 + 9 * static_cast<int>(text.size());
  };
  if (v.ok.empty()) {
    legend(blue, "path");
  } else {
    legend(green, v.ok_legend);
    legend(red, v.not_ok_legend);
  }
  cv::putText(img, "north up (terrain frame: x east, y north)", {img.cols - 330, 32}, font, 0.45, black, 1,
              cv::LINE_AA);
  SELENE_THROW_UNLESS(cv::imwrite(png.string(), img), "{}: cannot write the plot", png.string());
}

}  // namespace selene::cli
