// The readable report of a mission run (report.md beside report.json and the
// plots): the run's time, distance and energy side by side with a reference
// (e.g. the LSOS paper's Table 1 or 2, named by report.reference.* keys), the
// power, route, slope and line-of-sight figures, and the plots.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "selene/runtime/config.h"

namespace selene::report {

struct ReportReference {
  std::string source;  // empty: no reference column
  double time_s = 0, distance_m = 0, energy_kWh = 0;  // 0: not given
  std::string notes;   // what differs between the reference and the run, and why
};

// Keys report.reference.source, .time_s, .distance_m, .energy_kWh, .notes.
void AddReportSchema(Schema* schema);
ReportReference ReportReferenceFromConfig(const Config& config);
nlohmann::json ReferenceJson(const ReportReference& r);

// The plots of a run: the files written (names in the run's folder) and,
// for each one left out, why ("speed.png: the rover never moved").
struct PlotList {
  std::vector<std::string> files;
  std::vector<std::string> not_drawn;
};

// Writes report.md from the fields of report.json and the plots. Throws
// selene::Error when the file cannot be written.
void WriteMissionReport(const std::filesystem::path& md, const nlohmann::json& report, const PlotList& plots,
                        const ReportReference& reference);

}  // namespace selene::report
