#include "session/scenario_schema.h"

#include "report/mission_report.h"

#include "selene/io/io_params.h"
#include "selene/io/link.h"
#include "selene/render/render_params.h"
#include "selene/runtime/runtime_params.h"
#include "selene/vehicle/mission_params.h"

namespace selene::session {

const Schema& ScenarioSchema() {
  static const Schema schema = [] {
    Schema s;
    AddRuntimeSchema(&s);
    vehicle::AddMissionSchema(&s);
    io::AddIoSchema(&s);
    io::AddLinkSchema(&s);
    render::AddRenderSchema(&s);
    report::AddReportSchema(&s);
    return s;
  }();
  return schema;
}

}  // namespace selene::session
