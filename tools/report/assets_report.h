// The readable report of a run with several assets (report.md beside
// report.json): the run's figures, each asset, each rover's link to the
// base over time (direct, relayed and through whom, none) with the link
// budget it was judged by, and the plots.
#pragma once

#include <filesystem>

#include <nlohmann/json.hpp>

#include "report/mission_report.h"

namespace selene::report {

// From report.json's fields (session/assets_run.h writes them). Throws
// selene::Error when the file cannot be written.
void WriteAssetsReport(const std::filesystem::path& md, const nlohmann::json& report, const PlotList& plots);

}  // namespace selene::report
