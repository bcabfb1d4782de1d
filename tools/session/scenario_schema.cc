#include "session/scenario_schema.h"

#include <fstream>
#include <string_view>
#include <string>

#include <fmt/format.h>

#include "report/mission_report.h"
#include "session/assets.h"

#include "selene/io/io_params.h"
#include "selene/io/link.h"
#include "selene/render/render_params.h"
#include "selene/runtime/check.h"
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
    AddAssetSchema(&s);
    return s;
  }();
  return schema;
}

namespace {

// True when a YAML file's top level looks like a sweep file's.
bool LooksLikeSweepFile(const std::filesystem::path& file) {
  std::ifstream in(file);
  // a top-level key: at the line's start, a name, optional blanks, a colon
  const auto key = [](const std::string& line, std::string_view name) {
    if (line.compare(0, name.size(), name) != 0) return false;
    const size_t colon = line.find_first_not_of(" \t", name.size());
    return colon != std::string::npos && line[colon] == ':';
  };
  bool scenario = false, sweep = false;
  for (std::string line; std::getline(in, line);) {
    scenario = scenario || key(line, "scenario");
    sweep = sweep || key(line, "runs") || key(line, "parameters") || key(line, "figures");
  }
  return scenario && sweep;
}

}  // namespace

Config LoadScenario(const std::filesystem::path& file, const std::vector<std::string>& overrides) {
  try {
    return LoadConfig(ScenarioSchema(), file, overrides);
  } catch (const Error& e) {
    if (LooksLikeSweepFile(file))
      throw Error(fmt::format("{}\n{} is a sweep file, not a scenario: run it with `selene sweep {}`", e.what(),
                              file.string(), file.string()));
    throw;
  }
}

}  // namespace selene::session
