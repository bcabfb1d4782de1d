// `selene validate LOG [--rules FILE] [--out DIR]`: checks the commands of a
// candump -l log, or the Twist commands of an MCAP recording (LOG.mcap),
// against the validation rules, writes DIR/validation.json
// and prints a readable summary. `selene bench can`: frames per second the
// decoder and validator take on one core.
#pragma once

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "selene/io/command_validation.h"

namespace selene::cli {

// The validation report as JSON (validation.json), and its readable summary.
nlohmann::json ValidationJson(const io::ValidationReport& report);
std::string ValidationSummary(const io::ValidationReport& report, const std::string& source);

// Returns the exit code: 0 when the log is clean, 3 when it has violations.
int ValidateCommand(const std::filesystem::path& log, const std::filesystem::path& rules,
                    const std::filesystem::path& out_dir);

nlohmann::json BenchCan(int frames, int repeats);

}  // namespace selene::cli
