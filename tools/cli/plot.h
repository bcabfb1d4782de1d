// Line plots as PNG (OpenCV drawing), for run reports.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace selene::cli {

// One series y(x) with axes, ticks at round numbers, labels and a title.
// Throws selene::Error if the file cannot be written.
void WriteLinePlot(const std::filesystem::path& png, const std::string& title, const std::string& x_label,
                   const std::string& y_label, const std::vector<double>& x, const std::vector<double>& y);

}  // namespace selene::cli
