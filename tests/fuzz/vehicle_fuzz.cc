// The vehicle loader (LoadVehicle, vehicle/models/*.yaml) on arbitrary file
// contents.
#include "fuzz_support.h"
#include "selene/vehicle/vehicle_description.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static selene::fuzz::TempFile file("vehicle_fuzz.yaml");
  const auto& path = file.Write(data, size);
  selene::fuzz::ExpectError([&] { (void)selene::vehicle::LoadVehicle(path); });
  return 0;
}
