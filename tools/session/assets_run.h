// `selene run` of a scenario with `assets:` (session/assets.h): every rover
// a Mission of its own on the one terrain, Sun and clock, stepped by one
// loop in the order of the list (deterministic: two runs give the same
// bits), each with its own command source and watchdog, DDS namespace
// (telemetry and commands), CAN interface and telemetry log; once a
// simulated second each rover's link to the base, direct or relayed
// (selene/vehicle/relay_link.h). Writes OUT/report.json (the run's figures,
// then `assets`: each asset's own and its link over time), OUT/links.csv,
// OUT/plan.png (every path coloured by its link), OUT/report.md, and each
// rover's series and plots under OUT/<name>/.
#pragma once

#include "selene/runtime/config.h"
#include "session/run.h"

namespace selene::session {

// RunScenario hands a scenario with assets here; the same exit codes.
int RunAssets(const RunOptions& options, const Config& config);

}  // namespace selene::session
