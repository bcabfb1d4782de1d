// The frame the x-y plots share (line plot, histogram, scatter): a white
// image, a data window mapped into a box, round ticks with labels, a title,
// axis labels. Internal to the plot writers (plot.cc, sweep_plot.cc).
#pragma once

#include <cmath>
#include <filesystem>
#include <string>

#include <opencv2/core.hpp>

namespace selene::report {

inline const cv::Scalar kPlotBlack(0, 0, 0), kPlotGrey(215, 215, 215), kPlotBlue(180, 90, 20), kPlotRed(40, 40, 200),
    kPlotGreen(60, 150, 40);

// Black anti-aliased text of the plots' font; its width in pixels.
void PutText(cv::Mat& img, const std::string& text, cv::Point at, double scale, int thickness = 1,
             const cv::Scalar& colour = kPlotBlack);
int TextWidth(const std::string& text, double scale, int thickness = 1);

class PlotFrame {
 public:
  static constexpr int kW = 900, kH = 560, kLeft = 100, kRight = 30, kTop = 50, kBottom = 70;

  // Data window [x0, x1] x [y0, y1] (non-empty) mapped onto the box.
  PlotFrame(double x0, double x1, double y0, double y1);

  int X(double v) const { return static_cast<int>(std::lround(kLeft + (v - x0_) / (x1_ - x0_) * (kW - kLeft - kRight))); }
  int Y(double v) const {
    return static_cast<int>(std::lround(kH - kBottom - (v - y0_) / (y1_ - y0_) * (kH - kTop - kBottom)));
  }
  double x0() const { return x0_; }
  double x1() const { return x1_; }

  // Ticks at round numbers with labels below / left of the box: grid lines
  // across the box, or (x only) short tick marks under it.
  void XTicks(bool grid);
  void YTicks();
  void Box();
  // Top left, scaled down to fit the width when long.
  void Title(const std::string& title);
  void XLabel(const std::string& label);
  void YLabel(const std::string& label);  // turned, along the left edge
  // The part of the image inside the box, for drawing clipped to it (its
  // pixel (0, 0) is the image's (kLeft, kTop)).
  cv::Mat Inside() { return img_(cv::Rect(kLeft, kTop, kW - kLeft - kRight, kH - kTop - kBottom)); }

  cv::Mat& image() { return img_; }
  // Throws selene::Error if the file cannot be written.
  void Write(const std::filesystem::path& png) const;

 private:
  cv::Mat img_;
  double x0_, x1_, y0_, y1_;
};

// Writes img as PNG; throws selene::Error naming the file if it cannot.
void WritePng(const std::filesystem::path& png, const cv::Mat& img);

}  // namespace selene::report
