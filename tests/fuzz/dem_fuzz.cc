// The DEM importer's reader (ReadDem: GDAL open, georeferencing and CRS
// checks, scale/offset/nodata, reprojection to the local frame) on
// arbitrary file contents: GeoTIFF and ASCII grid seeds. GDAL needs a file
// name; the input is written to a temporary file.
#include <gdal.h>

#include "fuzz_support.h"
#include "selene/terrain/dem.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static selene::fuzz::TempFile file("dem_fuzz");
  const auto& path = file.Write(data, size);
  selene::fuzz::ExpectError([&] { (void)selene::terrain::ReadDem(path); });
  return 0;
}
