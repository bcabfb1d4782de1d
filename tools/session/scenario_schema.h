// The full scenario schema: every module's keys, composed here (tools/ is
// the composition root).
#pragma once

#include "selene/runtime/config.h"

namespace selene::session {

const Schema& ScenarioSchema();

// LoadConfig with the scenario schema; a sweep file (top-level `scenario:`
// with `runs:` or `parameters:`) given where a scenario belongs is told to
// use `selene sweep`.
Config LoadScenario(const std::filesystem::path& file, const std::vector<std::string>& overrides = {});

}  // namespace selene::session
