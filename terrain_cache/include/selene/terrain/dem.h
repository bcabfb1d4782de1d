// Reading digital elevation models through GDAL (GeoTIFF, PDS3/ISIS3/PDS4,
// ASCII grids and anything else GDAL reads), into a HeightGrid in a local
// metric frame.
//
// Frames. A DEM in a projected metric CRS (polar stereographic, UTM, ...)
// keeps its own grid and frame by default: no resampling, x/y are the CRS's
// easting and northing (local_frame reprojects it like a geographic one). A DEM in geographic coordinates is reprojected by GDAL/PROJ
// (gdalwarp, bilinear) to a local frame centred on the area of interest
// (the centre is at x = y = 0): polar stereographic with true scale at the
// centre latitude when |lat| >= 80 deg, an oblique stereographic (local
// tangent plane) elsewhere, on the body's own sphere. Scale and offset are applied; NoData (and any
// GDAL mask) becomes a cleared kValid flag and stays missing. Hole filling
// happens only when asked (fill_nodata), and filled posts carry kFilled.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "selene/terrain/height_grid.h"
#include "selene/terrain/tile_cache.h"

namespace selene::terrain {

// What an import may hold in memory by default (`selene terrain import
// --memory-mb`).
inline constexpr int64_t kDefaultImportMemoryBytes = 512LL << 20;

struct DemReadOptions {
  // Geographic DEMs: centre of the local frame (default: the DEM's centre)
  // and half-width of the area to cut out (default: the whole DEM, allowed
  // when it spans at most 60 deg).
  std::optional<double> center_lat_deg;
  std::optional<double> center_lon_deg;
  std::optional<double> half_extent_m;
  // Post spacing of a reprojected grid (default: the source resolution at
  // the centre).
  std::optional<double> spacing_m;
  // Projected DEMs too: reproject into the local frame centred on the DEM
  // (true scale at its centre) instead of keeping the DEM's own grid.
  bool local_frame = false;
  // Opt-in: GDAL's inverse-distance hole filling, marked kFilled.
  bool fill_nodata = false;
  double fill_max_distance_posts = 100.0;
  // What ImportDem may hold in memory for its own buffers, whatever the
  // raster's size (see ImportDem). ReadDem reads a reprojected DEM's source
  // statistics in windows of this size.
  int64_t memory_budget_bytes = kDefaultImportMemoryBytes;
};

struct DemInfo {
  std::string path;
  std::string driver;
  std::string source_crs_wkt;
  std::string crs_wkt;       // of the grid returned
  bool reprojected = false;
  int source_width = 0, source_height = 0;
  double scale = 1.0, offset = 0.0;
  std::optional<double> nodata;
  double valid_fraction = 0.0;  // of the source posts
  double min_z = 0.0, max_z = 0.0;
  double body_radius_m = 0.0;   // semi-major axis of the CRS's body
  double center_lat_deg = 0.0, center_lon_deg = 0.0;
  // True distances on the body between the raster's corners (the width and
  // height of its footprint), which differ from grid distances by the
  // projection's scale factor.
  double ground_width_m = 0.0, ground_height_m = 0.0;
};

struct Dem {
  HeightGrid grid;
  DemInfo info;
};

// Throws selene::Error naming the file and the problem: missing, empty,
// truncated or corrupt file, no georeferencing, no or unknown CRS, a DEM
// that holds no valid post.
Dem ReadDem(const std::filesystem::path& path, const DemReadOptions& options = {});

// Reads band 1 as it is, in the DEM's own CRS units (degrees for a
// geographic DEM), with scale, offset and mask applied. For inspection and
// tests; the simulation uses ReadDem.
Dem ReadDemNative(const std::filesystem::path& path);

// Imports a DEM into a terrain cache at cache_dir. A DEM in a projected
// CRS (no reprojection, no filling) is streamed: read in windows of a row
// of tiles, or of as many tile columns as fit options.memory_budget_bytes
// when a row does not, and the coarser levels built through a tile cache
// bounded by it too -- so neither the raster's size nor its width sets the memory
// an import takes (GDAL's 64 MiB block cache comes on top). Otherwise the
// grid to cache (reprojected, or the source for hole filling) is held
// whole, and must fit the budget. Refused before anything is written, with
// the sizes in the message: a cache that would not fit the free space of
// cache_dir's file system, or a budget too small for even one window of a
// tile. Running out of memory anyway (the budget is more than the process
// may take) is reported as that, never as a damaged file. Returns what was
// read; throws like ReadDem.
DemInfo ImportDem(const std::filesystem::path& path, const std::filesystem::path& cache_dir,
                  const DemReadOptions& options = {}, int tile_size = 256);

// Writes a Float32 GeoTIFF (NaN for missing posts) strip by strip, for
// rasters larger than memory. Compression is optional: an uncompressed
// file reads fastest and has a predictable size.
class GeoTiffWriter {
 public:
  GeoTiffWriter(const std::filesystem::path& path, const GridGeometry& geometry, const std::string& crs_wkt,
                bool compress = true);
  ~GeoTiffWriter();
  GeoTiffWriter(const GeoTiffWriter&) = delete;
  GeoTiffWriter& operator=(const GeoTiffWriter&) = delete;
  // Posts j in [j0, j0 + strip.height()) (j grows north), all i.
  void WriteRows(int j0, const HeightGrid& strip);
  // Flushes and closes; throws if GDAL reports a failure.
  void Close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Writes a grid as a Float32 GeoTIFF (NaN for missing posts).
void WriteGeoTiff(const HeightGrid& grid, const std::string& crs_wkt, const std::filesystem::path& path);

// WKT of a local frame on a sphere of the given radius centred at
// (lat, lon): oblique stereographic, or polar stereographic with true scale
// at lat when |lat| >= 80 deg -- the frames the importer reprojects to.
std::string LocalFrameWkt(double lat_deg, double lon_deg, double radius_m);

// Projects a point given in degrees of latitude and east longitude on the
// frame's own sphere (or ellipsoid) into the projected frame crs_wkt (x, y
// in metres), e.g. a cache's index().crs_wkt. Throws selene::Error for a
// frame that is not projected or a point it cannot hold.
std::array<double, 2> GeographicToFrame(const std::string& crs_wkt, double lat_deg, double lon_deg);

// Latitude and longitude of points of a projected frame (the inverse of
// GeographicToFrame), and the grid convergence there: the angle from the
// frame's +y to true north, positive when true north lies toward +x. A
// direction given in local east/north (e, n) is, in the frame,
// e (cos g, -sin g) + n (sin g, cos g). Throws selene::Error for a frame
// that is not projected.
class FrameGeography {
 public:
  explicit FrameGeography(const std::string& crs_wkt);
  ~FrameGeography();
  FrameGeography(const FrameGeography&) = delete;
  FrameGeography& operator=(const FrameGeography&) = delete;
  // {lat_deg, lon_deg}; NaN where the frame cannot say
  std::array<double, 2> ToGeographic(double x, double y) const;
  double ConvergenceRad(double x, double y) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Writes an 8-bit RGB image (row 0 at the top) as PNG.
void WritePng(const std::vector<uint8_t>& rgb, int width, int height, const std::filesystem::path& path);

}  // namespace selene::terrain
