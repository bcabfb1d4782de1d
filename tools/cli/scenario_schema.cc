#include "cli/scenario_schema.h"

#include "selene/runtime/runtime_params.h"

namespace selene::cli {

const Schema& ScenarioSchema() {
  static const Schema schema = [] {
    Schema s;
    AddRuntimeSchema(&s);
    return s;
  }();
  return schema;
}

}  // namespace selene::cli
