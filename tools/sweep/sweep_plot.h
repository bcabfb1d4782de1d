// Plots of a sweep as PNG (OpenCV drawing): a tornado chart of how a figure
// goes with each parameter, and a figure against one parameter (the
// histogram of a figure over the runs is plot.h's).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace selene::sweep {

// Horizontal bars of correlation coefficients in [-1, 1], one per label,
// largest magnitude on top; an empty coefficient is drawn as "n/a".
void WriteTornado(const std::filesystem::path& png, const std::string& title, const std::vector<std::string>& labels,
                  const std::vector<std::optional<double>>& r);

// A scatter plot of y against x (paired, equal sizes) with the
// least-squares line.
void WriteScatter(const std::filesystem::path& png, const std::string& title, const std::string& x_label,
                  const std::string& y_label, const std::vector<double>& x, const std::vector<double>& y);

}  // namespace selene::sweep
