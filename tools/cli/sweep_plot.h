// Plots of a sweep as PNG (OpenCV drawing): a histogram of a figure over
// the runs, a tornado chart of how a figure goes with each parameter, and
// a figure against one parameter.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace selene::cli {

// A histogram of `values` in `bins` equal bins (0: about sqrt(n), 5..40)
// with the mean and the p5/p95 marked. Throws selene::Error if the file
// cannot be written.
void WriteHistogram(const std::filesystem::path& png, const std::string& title, const std::string& x_label,
                    const std::vector<double>& values, int bins = 0);

// Horizontal bars of correlation coefficients in [-1, 1], one per label,
// largest magnitude on top; an empty coefficient is drawn as "n/a".
void WriteTornado(const std::filesystem::path& png, const std::string& title, const std::vector<std::string>& labels,
                  const std::vector<std::optional<double>>& r);

// A scatter plot of y against x (paired, equal sizes) with the
// least-squares line.
void WriteScatter(const std::filesystem::path& png, const std::string& title, const std::string& x_label,
                  const std::string& y_label, const std::vector<double>& x, const std::vector<double>& y);

}  // namespace selene::cli
