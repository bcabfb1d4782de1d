// A command-validation report (io::ValidationReport) as a file
// (validation.json, can_validation.json, dds_validation.json,
// plan_validation.json) and as the readable summary the commands print.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "selene/io/command_validation.h"

namespace selene::report {

nlohmann::json ValidationJson(const io::ValidationReport& report);
std::string ValidationSummary(const io::ValidationReport& report, const std::string& source);

}  // namespace selene::report
