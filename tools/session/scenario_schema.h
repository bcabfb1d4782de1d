// The full scenario schema: every module's keys, composed here (tools/ is
// the composition root).
#pragma once

#include "selene/runtime/config.h"

namespace selene::session {

const Schema& ScenarioSchema();

}  // namespace selene::session
