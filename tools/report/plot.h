// Plots as PNG (OpenCV drawing), for run reports: line plots, histograms and
// a plan view of a path over a terrain map.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "selene/terrain/height_grid.h"

namespace selene::report {

// A round tick step giving about n ticks over span (1, 2 or 5 x 10^k), and
// a tick's label with as many decimals as the step needs.
double NiceStep(double span, int n);
std::string TickLabel(double v, double step);

// One series y(x) with axes, ticks at round numbers, labels and a title.
// Throws selene::Error if the file cannot be written.
void WriteLinePlot(const std::filesystem::path& png, const std::string& title, const std::string& x_label,
                   const std::string& y_label, const std::vector<double>& x, const std::vector<double>& y);

// A histogram of values in `bins` equal bins from the least to the largest
// value (bins <= 0: about sqrt(n), 5..40); bars are the fraction of the
// samples in each bin, or their count with counted_as (e.g. "runs"). With
// marks, the mean (red) and the 5th and 95th percentiles (green, dashed) are
// drawn and written above the frame. An empty list draws an empty frame
// saying so. Throws as WriteLinePlot.
struct HistogramMarks {
  double mean = 0, p5 = 0, p95 = 0;
};
void WriteHistogram(const std::filesystem::path& png, const std::string& title, const std::string& x_label,
                    const std::vector<double>& values, int bins, const std::optional<HistogramMarks>& marks = {},
                    const std::string& counted_as = "");

// A path in plan view (terrain frame, x east, y north, metres, north up),
// drawn over a background map whose pixels are the posts of `geometry`
// (zoomed by an integer factor; terrain::ShadedRelief gives one), or over
// white with equal axes when there is none. Points are green where ok[k]
// (red where not), blue when ok is empty; marks are labelled points.
struct PlanView {
  std::string title;
  std::vector<double> x, y;
  std::vector<bool> ok;
  std::string ok_legend, not_ok_legend;
  struct Mark {
    double x, y;
    std::string label;
  };
  std::vector<Mark> marks;
  // More paths (several rovers), each point coloured by its state k:
  // state_legends[k] names it, in the colours green, orange, red, purple,
  // grey (k = 0..4); each path is labelled at its start.
  struct Path {
    std::vector<double> x, y;
    std::vector<uint8_t> state;
    std::string label;
  };
  std::vector<Path> paths;
  std::vector<std::string> state_legends;
  std::vector<uint8_t> background;  // RGB, row 0 at the top
  int background_width = 0, background_height = 0;
  terrain::GridGeometry geometry;
};
void WritePlanView(const std::filesystem::path& png, const PlanView& view);

}  // namespace selene::report
