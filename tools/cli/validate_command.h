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

// Returns the exit code: 0 when the log is clean, 3 when it has violations.
// A plan (LOG.csv of t_s,linear_m_s,yaw_rate_rad_s) is run faster than real
// time on `scenario` (rover.command: external) with the full vehicle: rule
// violations and the hazards the run meets (tip-over margin, stall,
// battery, line of sight, terrain slope past the vehicle's
// limits.max_slope_deg) both count.
int ValidateCommand(const std::filesystem::path& log, const std::filesystem::path& rules,
                    const std::filesystem::path& out_dir, const std::filesystem::path& scenario = {});

nlohmann::json BenchCan(int frames, int repeats);

}  // namespace selene::cli
