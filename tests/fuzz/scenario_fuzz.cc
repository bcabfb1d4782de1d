// The scenario loader (`selene run/validate SCENARIO.yaml`): LoadConfig's
// YAML reading and checking against the full scenario schema
// (tools/session/scenario_schema.cc), from text.
#include <string_view>

#include "session/scenario_schema.h"
#include "fuzz_support.h"
#include "selene/runtime/config.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view yaml(reinterpret_cast<const char*>(data), size);
  selene::fuzz::ExpectError([&] {
    const selene::Config c = selene::LoadConfigFromString(selene::session::ScenarioSchema(), yaml, "fuzz.yaml");
    // every key reads back with its own type
    for (const selene::Field& f : c.schema().fields()) {
      switch (f.type) {
        case selene::FieldType::kBool: (void)c.GetBool(f.key); break;
        case selene::FieldType::kInt: (void)c.GetInt(f.key); break;
        case selene::FieldType::kDouble: (void)c.GetDouble(f.key); break;
        case selene::FieldType::kUtcTime: (void)c.GetUtcTaiNs(f.key); break;
        default: (void)c.GetString(f.key); break;
      }
    }
  });
  return 0;
}
