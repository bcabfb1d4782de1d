#include "report/plot.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "report/plot_frame.h"
#include "selene/runtime/check.h"

namespace selene::report {

double NiceStep(double span, int n) {
  const double raw = span / n, mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  return (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10) * mag;
}

std::string TickLabel(double v, double step) {
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step))));
  return fmt::format("{:.{}f}", std::abs(v) < 1e-12 * step ? 0.0 : v, decimals);  // no "-0.0"
}

void PutText(cv::Mat& img, const std::string& text, cv::Point at, double scale, int thickness,
             const cv::Scalar& colour) {
  cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, thickness, cv::LINE_AA);
}

int TextWidth(const std::string& text, double scale, int thickness) {
  int base = 0;
  return cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, scale, thickness, &base).width;
}

void WritePng(const std::filesystem::path& png, const cv::Mat& img) {
  SELENE_THROW_UNLESS(cv::imwrite(png.string(), img), "{}: cannot write the plot", png.string());
}

PlotFrame::PlotFrame(double x0, double x1, double y0, double y1)
    : img_(kH, kW, CV_8UC3, cv::Scalar(255, 255, 255)), x0_(x0), x1_(x1), y0_(y0), y1_(y1) {
  SELENE_DEMAND(x1 > x0 && y1 > y0);
}

void PlotFrame::XTicks(bool grid) {
  const double step = NiceStep(x1_ - x0_, 8);
  for (double v = std::ceil(x0_ / step) * step; v <= x1_ + 1e-9 * step; v += step) {
    if (grid) {
      cv::line(img_, {X(v), kTop}, {X(v), kH - kBottom}, kPlotGrey, 1);
    } else {
      cv::line(img_, {X(v), kH - kBottom}, {X(v), kH - kBottom + 5}, kPlotBlack, 1);
    }
    const std::string text = TickLabel(v, step);
    PutText(img_, text, {X(v) - TextWidth(text, 0.45) / 2, kH - kBottom + 22}, 0.45);
  }
}

void PlotFrame::YTicks() {
  const double step = NiceStep(y1_ - y0_, 6);
  for (double v = std::ceil(y0_ / step) * step; v <= y1_ + 1e-9 * step; v += step) {
    cv::line(img_, {kLeft, Y(v)}, {kW - kRight, Y(v)}, kPlotGrey, 1);
    const std::string text = TickLabel(v, step);
    PutText(img_, text, {kLeft - 6 - TextWidth(text, 0.45), Y(v) + 5}, 0.45);
  }
}

void PlotFrame::Box() { cv::rectangle(img_, {kLeft, kTop}, {kW - kRight, kH - kBottom}, kPlotBlack, 1); }

void PlotFrame::Title(const std::string& title) {
  const double scale = std::min(0.7, 0.7 * (kW - kLeft - 10) / std::max(1, TextWidth(title, 0.7, 2)));
  PutText(img_, title, {kLeft, 32}, scale, 2);
}

void PlotFrame::XLabel(const std::string& label) {
  PutText(img_, label, {kW / 2 - TextWidth(label, 0.55) / 2, kH - 26}, 0.55);
}

void PlotFrame::YLabel(const std::string& label) {
  cv::Mat strip(30, kH - kTop - kBottom, CV_8UC3, cv::Scalar(255, 255, 255));
  PutText(strip, label, {5, 22}, 0.55);
  cv::Mat turned;
  cv::rotate(strip, turned, cv::ROTATE_90_COUNTERCLOCKWISE);
  turned.copyTo(img_(cv::Rect(2, kTop, turned.cols, turned.rows)));
}

void PlotFrame::Write(const std::filesystem::path& png) const { WritePng(png, img_); }

void WriteLinePlot(const std::filesystem::path& png, const std::string& title, const std::string& x_label,
                   const std::string& y_label, const std::vector<double>& x, const std::vector<double>& y) {
  SELENE_DEMAND(x.size() == y.size());
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  if (!x.empty()) {
    x0 = *std::min_element(x.begin(), x.end());
    x1 = *std::max_element(x.begin(), x.end());
    y0 = std::min(0.0, *std::min_element(y.begin(), y.end()));
    y1 = *std::max_element(y.begin(), y.end());
  }
  if (x1 <= x0) x1 = x0 + 1;
  if (y1 <= y0) y1 = y0 + 1;
  PlotFrame f(x0, x1, y0, y1 + 0.05 * (y1 - y0));
  f.XTicks(/*grid=*/true);
  f.YTicks();
  f.Box();
  std::vector<cv::Point> pts;
  pts.reserve(x.size());
  for (size_t k = 0; k < x.size(); ++k) pts.emplace_back(f.X(x[k]), f.Y(y[k]));
  if (pts.size() >= 2) cv::polylines(f.image(), pts, false, kPlotBlue, 2, cv::LINE_AA);
  f.Title(title);
  f.XLabel(x_label);
  f.YLabel(y_label);
  f.Write(png);
}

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
  // headroom above the tallest bar for the legend and the count
  PlotFrame f(lo, hi, 0, std::max(1e-9, *std::max_element(frac.begin(), frac.end())) * 1.12);
  constexpr int kTop = PlotFrame::kTop, kBottom = PlotFrame::kH - PlotFrame::kBottom;
  cv::Mat& img = f.image();
  f.XTicks(/*grid=*/false);
  f.YTicks();
  for (int b = 0; b < bins; ++b) {
    if (frac[b] <= 0) continue;
    const cv::Point p0(f.X(lo + (hi - lo) * b / bins) + 1, f.Y(frac[b]));
    const cv::Point p1(f.X(lo + (hi - lo) * (b + 1) / bins) - 1, kBottom);
    cv::rectangle(img, p0, p1, kPlotBlue, cv::FILLED);
  }
  if (marks && !finite.empty()) {
    const auto x = [&](double v) { return f.X(std::clamp(v, lo, hi)); };
    cv::line(img, {x(marks->mean), kTop}, {x(marks->mean), kBottom}, kPlotRed, 2, cv::LINE_AA);
    for (const double q : {marks->p5, marks->p95})
      for (int y = kTop; y < kBottom; y += 12) cv::line(img, {x(q), y}, {x(q), y + 6}, kPlotGreen, 2);
    PutText(img, fmt::format("mean {:.5g} (red)   p5 {:.5g}  p95 {:.5g} (green)", marks->mean, marks->p5, marks->p95),
            {PlotFrame::kLeft + 8, kTop + 20}, 0.45);  // inside the frame, top left
  }
  f.Box();
  f.Title(title);
  // the sample count inside the frame, top right (clear of a long title)
  const std::string n = fmt::format("{} samples", finite.size());
  PutText(img, n, {PlotFrame::kW - PlotFrame::kRight - 8 - TextWidth(n, 0.5), kTop + 20}, 0.5);
  if (finite.empty()) PutText(img, "no samples", {PlotFrame::kW / 2 - 60, PlotFrame::kH / 2}, 0.8, 2);
  f.XLabel(x_label);
  PutText(img, counted_as.empty() ? "fraction" : counted_as, {8, kTop - 12}, 0.5);
  f.Write(png);
}

void WritePlanView(const std::filesystem::path& png, const PlanView& v) {
  SELENE_DEMAND(v.x.size() == v.y.size() && (v.ok.empty() || v.ok.size() == v.x.size()));
  constexpr int kMap = 1000, kTop = 50, kBottom = 40, kMargin = 20;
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
    for (const auto& path : v.paths) {
      for (size_t k = 0; k < path.x.size(); ++k) {
        x0 = std::min(x0, path.x[k]), x1 = std::max(x1, path.x[k]);
        y0 = std::min(y0, path.y[k]), y1 = std::max(y1, path.y[k]);
      }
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
  const cv::Scalar palette[5] = {green, cv::Scalar(0, 140, 255), red, cv::Scalar(160, 40, 160),
                                 cv::Scalar(128, 128, 128)};
  for (const auto& path : v.paths) {
    SELENE_DEMAND(path.x.size() == path.y.size() && path.state.size() == path.x.size());
    for (size_t k = 1; k < path.x.size(); ++k)
      cv::line(map, P(path.x[k - 1], path.y[k - 1]), P(path.x[k], path.y[k]), palette[std::min<int>(path.state[k], 4)],
               3, cv::LINE_AA);
    if (path.x.empty()) continue;
    const cv::Point p = P(path.x.front(), path.y.front());
    cv::drawMarker(map, p, black, cv::MARKER_TRIANGLE_UP, 14, 2);
    const cv::Point q = P(path.x.back(), path.y.back());
    cv::drawMarker(map, q, black, cv::MARKER_SQUARE, 10, 2);
    PutText(map, path.label, q + cv::Point(8, 14), 0.5, 2);
    PutText(map, path.label, q + cv::Point(8, 14), 0.5, 1, cv::Scalar(255, 255, 255));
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
    PutText(map, label, p + cv::Point(8, -6), 0.5, 2);
    PutText(map, label, p + cv::Point(8, -6), 0.5, 1, cv::Scalar(255, 255, 255));
  }
  if (!v.x.empty()) cv::drawMarker(map, P(v.x.front(), v.y.front()), black, cv::MARKER_TRIANGLE_UP, 14, 2);
  cv::Mat img(map.rows + kTop + kBottom, map.cols + 2 * kMargin, CV_8UC3, cv::Scalar(255, 255, 255));
  map.copyTo(img(cv::Rect(kMargin, kTop, map.cols, map.rows)));
  PutText(img, v.title, {kMargin, 32}, 0.7, 2);
  // scale bar: a round length near a fifth of the map
  const double bar_m = NiceStep(map.cols / sx, 5);
  const int bar_px = static_cast<int>(std::lround(bar_m * sx));
  const int by = kTop + map.rows + 22;
  cv::line(img, {kMargin, by}, {kMargin + bar_px, by}, black, 3);
  PutText(img, bar_m >= 1000 ? fmt::format("{:g} km", bar_m / 1000) : fmt::format("{:g} m", bar_m),
          {kMargin + bar_px + 8, by + 5}, 0.5);
  int lx = kMargin + bar_px + 120;
  const auto legend = [&](const cv::Scalar& c, const std::string& text) {
    if (text.empty()) return;
    cv::line(img, {lx, by}, {lx + 30, by}, c, 3);
    PutText(img, text, {lx + 36, by + 5}, 0.5);
    lx += 60 + 9 * static_cast<int>(text.size());
  };
  if (!v.paths.empty()) {
    for (size_t k = 0; k < v.state_legends.size() && k < 5; ++k) legend(palette[k], v.state_legends[k]);
  } else if (v.ok.empty()) {
    legend(blue, "path");
  } else {
    legend(green, v.ok_legend);
    legend(red, v.not_ok_legend);
  }
  PutText(img, "north up (terrain frame: x east, y north)", {img.cols - 330, 32}, 0.45);
  WritePng(png, img);
}

}  // namespace selene::report
