#include "selene/terrain/dem.h"

#include <cpl_conv.h>
#include <cpl_error.h>
#include <gdal_alg.h>
#include <gdal_priv.h>
#include <gdal_utils.h>
#include <ogr_spatialref.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <new>
#include <numbers>
#include <vector>

#include "selene/runtime/check.h"
#include "gdal_support.h"

namespace selene::terrain {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// Memory per post of a read window: the Float64 heights and the mask byte
// GDAL fills, the grid (float height, flag byte) they become, and the
// buffer GDAL's NoData mask band reads the band into (up to 8 bytes).
constexpr int64_t kWindowBytesPerPost = 8 + 1 + 5 + 8;
// A grid held whole (reprojection, hole filling) costs its window read
// (kWindowBytesPerPost) and, when reprojected, the Float64 MEM raster
// gdalwarp writes into, alive while the grid is read from it.
constexpr int64_t kWarpedBytesPerPost = 8;
// Hole filling's own copies beside the grid: GDAL's Float32 and mask
// rasters, our mask and the filled heights read back.
constexpr int64_t kFillBytesPerPost = 4 + 1 + 1 + 4;
// The cache index reads levels of at most this many posts a side.
constexpr int kMaxCacheSide = 1 << 24;

double Mib(double bytes) { return bytes / (1 << 20); }

// A byte count for messages, in the unit that suits it.
std::string Bytes(double bytes) {
  static constexpr const char* kUnits[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB"};
  int u = 0;
  double v = bytes;
  while (v >= 1024 && u < 5) {
    v /= 1024;
    ++u;
  }
  return u == 0 ? fmt::format("{:.0f} B", bytes) : fmt::format("{:.0f} bytes ({:.1f} {})", bytes, v, kUnits[u]);
}

struct GeoTransform {
  double gt[6];
};

GeoTransform ReadGeoTransform(GDALDataset* ds, const std::string& path) {
  GeoTransform g{};
  SELENE_THROW_UNLESS(ds->GetGeoTransform(g.gt) == CE_None,
                      "{}: the DEM has no georeferencing (no geotransform)", path);
  SELENE_THROW_UNLESS(g.gt[2] == 0.0 && g.gt[4] == 0.0,
                      "{}: rotated or sheared rasters are not supported (geotransform terms {} and {})", path,
                      g.gt[2], g.gt[4]);
  SELENE_THROW_UNLESS(g.gt[1] != 0.0 && g.gt[5] != 0.0, "{}: zero pixel size in the geotransform", path);
  return g;
}

// Reads band 1 into grids whose j grows north (GDAL's row 0 is the top
// row), a window of posts at a time. Heights get scale and offset; posts
// masked by GDAL (NoData, alpha, per-dataset masks) or not finite are
// missing. xy_scale converts CRS units to the grid's units. The window
// buffers are kept between reads (windows come in few sizes).
class BandReader {
 public:
  BandReader(GDALDataset* ds, const std::string& path, double xy_scale)
      : path_(path), band_(ds->GetRasterBand(1)), w_(ds->GetRasterXSize()), h_(ds->GetRasterYSize()),
        g_(ReadGeoTransform(ds, path)) {
    SELENE_THROW_UNLESS(w_ >= 2 && h_ >= 2, "{}: a DEM needs at least 2x2 posts, this one has {}x{}", path, w_, h_);
    int has = 0;
    scale_ = band_->GetScale(&has);
    if (!has) scale_ = 1.0;
    offset_ = band_->GetOffset(&has);
    if (!has) offset_ = 0.0;
    nodata_ = band_->GetNoDataValue(&has_nodata_);
    geo_.width = w_;
    geo_.height = h_;
    geo_.spacing_x = std::abs(g_.gt[1]) * xy_scale;
    geo_.spacing_y = std::abs(g_.gt[5]) * xy_scale;
    // Posts stand at pixel centres.
    geo_.origin_x = (g_.gt[1] > 0 ? g_.gt[0] + 0.5 * g_.gt[1] : g_.gt[0] + (w_ - 0.5) * g_.gt[1]) * xy_scale;
    geo_.origin_y = (g_.gt[5] < 0 ? g_.gt[3] + (h_ - 0.5) * g_.gt[5] : g_.gt[3] + 0.5 * g_.gt[5]) * xy_scale;
  }

  const GridGeometry& geometry() const { return geo_; }
  void FillInfo(DemInfo* info) const {
    info->scale = scale_;
    info->offset = offset_;
    info->nodata = has_nodata_ ? std::optional<double>(nodata_) : std::nullopt;
  }

  // The import's memory budget, named when a window cannot be allocated.
  void set_budget(int64_t bytes) { budget_ = bytes; }

  // Posts i in [i0, i0 + cols), j in [j0, j0 + rows), as a grid of their
  // own (its post (0, 0) is post (i0, j0)). Running out of memory, here or
  // in GDAL, says so and what the window needed: it is not a damaged file.
  HeightGrid ReadWindow(int i0, int cols, int j0, int rows) {
    const bool flip_y = g_.gt[5] < 0, flip_x = g_.gt[1] < 0;
    const int row0 = flip_y ? h_ - j0 - rows : j0;
    const int col0 = flip_x ? w_ - i0 - cols : i0;
    const size_t n = static_cast<size_t>(cols) * rows;
    // GDAL's own failure names what it could not allocate; the file's
    // block size says why (GDAL holds at least one block whole).
    const auto out_of_memory = [&](const std::string& gdal) {
      int bx = 0, by = 0;
      band_->GetBlockSize(&bx, &by);
      const double block = static_cast<double>(bx) * by * GDALGetDataTypeSizeBytes(band_->GetRasterDataType());
      return Error(fmt::format(
          "out of memory while reading {} rows {}..{}{}: needs {:.1f} MiB for a window of {}x{} posts{}{}{}", path_,
          row0, row0 + rows - 1, cols < w_ ? fmt::format(" columns {}..{}", col0, col0 + cols - 1) : "",
          Mib(static_cast<double>(n) * kWindowBytesPerPost), cols, rows,
          gdal.empty() ? ""
                       : fmt::format(", and GDAL reads the file in blocks of {}x{} posts ({:.1f} MiB each)", bx, by,
                                     Mib(block)),
          budget_ > 0 ? fmt::format(" (the import's memory budget is {:.0f} MiB; lower it, or free memory)",
                                    Mib(static_cast<double>(budget_)))
                      : "",
          gdal.empty() ? "" : ": " + gdal));
    };
    try {
      GridGeometry sg = geo_;
      sg.width = cols;
      sg.height = rows;
      if (i0 != 0) sg.origin_x = geo_.X(i0);  // post (0, 0) keeps the grid's own origin, bit for bit
      if (j0 != 0) sg.origin_y = geo_.Y(j0);
      HeightGrid strip(sg);
      raw_.resize(n);
      mask_.resize(n);
      GdalErrors errors;
      if (band_->RasterIO(GF_Read, col0, row0, cols, rows, raw_.data(), cols, rows, GDT_Float64, 0, 0) != CE_None) {
        if (errors.OutOfMemory()) throw out_of_memory(errors.Last());
        throw Error(fmt::format("{}: cannot read the heights (truncated or corrupt file?): {}", path_, errors.Last()));
      }
      if (band_->GetMaskBand()->RasterIO(GF_Read, col0, row0, cols, rows, mask_.data(), cols, rows, GDT_Byte, 0, 0) !=
          CE_None) {
        if (errors.OutOfMemory()) throw out_of_memory(errors.Last());
        throw Error(fmt::format("{}: cannot read the validity mask: {}", path_, errors.Last()));
      }
      for (int r = 0; r < rows; ++r) {
        const int j = flip_y ? rows - 1 - r : r;
        for (int col = 0; col < cols; ++col) {
          const int i = flip_x ? cols - 1 - col : col;
          const size_t k = static_cast<size_t>(r) * cols + col;
          const double v = raw_[k];
          if (mask_[k] != 0 && std::isfinite(v) && !(has_nodata_ && v == nodata_)) {
            strip.Set(i, j, static_cast<float>(v * scale_ + offset_));
          } else {
            strip.SetMissing(i, j);
          }
        }
      }
      return strip;
    } catch (const std::bad_alloc&) {
      throw out_of_memory("");
    }
  }

  // Frees the window buffers (before the next phase of an import).
  void Release() {
    std::vector<double>().swap(raw_);
    std::vector<uint8_t>().swap(mask_);
  }

 private:
  std::string path_;
  GDALRasterBand* band_;
  int w_, h_;
  GeoTransform g_;
  GridGeometry geo_;
  double scale_ = 1.0, offset_ = 0.0, nodata_ = 0.0;
  int has_nodata_ = 0;
  int64_t budget_ = 0;  // 0: none given
  std::vector<double> raw_;
  std::vector<uint8_t> mask_;
};

// Range and valid fraction of a grid; throws when nothing is valid.
void CountValid(const HeightGrid& grid, const std::string& path, DemInfo* info) {
  size_t valid = 0;
  double zmin = INFINITY, zmax = -INFINITY;
  for (size_t k = 0; k < grid.size(); ++k) {
    if (!(grid.flags_data()[k] & kValid)) continue;
    ++valid;
    zmin = std::min<double>(zmin, grid.data()[k]);
    zmax = std::max<double>(zmax, grid.data()[k]);
  }
  SELENE_THROW_UNLESS(valid > 0, "{}: the DEM holds no valid post (all {}x{} are NoData)", path, grid.width(),
                      grid.height());
  info->valid_fraction = static_cast<double>(valid) / static_cast<double>(grid.size());
  info->min_z = zmin;
  info->max_z = zmax;
}

HeightGrid ReadBand(GDALDataset* ds, const std::string& path, double xy_scale, DemInfo* info) {
  BandReader reader(ds, path, xy_scale);
  reader.FillInfo(info);
  HeightGrid grid = reader.ReadWindow(0, reader.geometry().width, 0, reader.geometry().height);
  CountValid(grid, path, info);
  return grid;
}

// CountValid over band 1 without holding it: windows of whole rows, or of
// part of a row when one row is more than budget_bytes, so that a source
// that is only resampled (reprojection) never has to fit memory whole.
void ScanValid(GDALDataset* ds, const std::string& path, int64_t budget_bytes, DemInfo* info) {
  BandReader reader(ds, path, 1.0);
  reader.FillInfo(info);
  const int w = reader.geometry().width, h = reader.geometry().height;
  const int64_t posts = std::max<int64_t>(1, budget_bytes / kWindowBytesPerPost);
  const int rows = static_cast<int>(std::clamp<int64_t>(posts / w, 1, h));
  const int cols = static_cast<int>(std::min<int64_t>(posts, w));
  size_t valid = 0;
  double zmin = INFINITY, zmax = -INFINITY;
  for (int j0 = 0; j0 < h; j0 += rows) {
    for (int i0 = 0; i0 < w; i0 += cols) {
      const HeightGrid window = reader.ReadWindow(i0, std::min(cols, w - i0), j0, std::min(rows, h - j0));
      for (size_t k = 0; k < window.size(); ++k) {
        if (!(window.flags_data()[k] & kValid)) continue;
        ++valid;
        zmin = std::min<double>(zmin, window.data()[k]);
        zmax = std::max<double>(zmax, window.data()[k]);
      }
    }
  }
  SELENE_THROW_UNLESS(valid > 0, "{}: the DEM holds no valid post (all {}x{} are NoData)", path, w, h);
  info->valid_fraction = static_cast<double>(valid) / static_cast<double>(static_cast<size_t>(w) * h);
  info->min_z = zmin;
  info->max_z = zmax;
}

const OGRSpatialReference* RequireCrs(GDALDataset* ds, const std::string& path) {
  const OGRSpatialReference* srs = ds->GetSpatialRef();
  SELENE_THROW_UNLESS(srs != nullptr && !srs->IsEmpty(),
                      "{}: unknown CRS: the DEM names no coordinate reference system, so it cannot be placed", path);
  SELENE_THROW_UNLESS(srs->IsProjected() || srs->IsGeographic(),
                      "{}: unknown CRS: '{}' is neither projected nor geographic", path,
                      srs->GetName() ? srs->GetName() : "?");
  return srs;
}

// Great-circle distance on a sphere of radius r (haversine).
double GroundDistance(double lat1, double lon1, double lat2, double lon2, double r) {
  const double s1 = std::sin((lat2 - lat1) * kDeg / 2), s2 = std::sin((lon2 - lon1) * kDeg / 2);
  const double a = s1 * s1 + std::cos(lat1 * kDeg) * std::cos(lat2 * kDeg) * s2 * s2;
  return 2 * r * std::asin(std::min(1.0, std::sqrt(a)));
}

// Transforms raster (col,row) pixel-edge coordinates to lon/lat degrees.
class ToLonLat {
 public:
  ToLonLat(const OGRSpatialReference& srs, const GeoTransform& g) : g_(g) {
    geog_.CopyGeogCSFrom(&srs);
    geog_.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
    src_ = srs;
    src_.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
    ct_.reset(OGRCreateCoordinateTransformation(&src_, &geog_));
  }
  bool operator()(double col, double row, double* lon, double* lat) const {
    double x = g_.gt[0] + col * g_.gt[1], y = g_.gt[3] + row * g_.gt[5];
    if (!ct_ || !ct_->Transform(1, &x, &y)) return false;
    *lon = x;
    *lat = y;
    return true;
  }

 private:
  GeoTransform g_;
  OGRSpatialReference src_, geog_;
  std::unique_ptr<OGRCoordinateTransformation> ct_;
};

void FillFootprint(GDALDataset* ds, const OGRSpatialReference& srs, const std::string& path, DemInfo* info) {
  const GeoTransform g = ReadGeoTransform(ds, path);
  const double w = ds->GetRasterXSize(), h = ds->GetRasterYSize();
  info->body_radius_m = srs.GetSemiMajor();
  ToLonLat to(srs, g);
  double lon[4], lat[4], clon, clat;
  const bool ok = to(0, 0, &lon[0], &lat[0]) && to(w, 0, &lon[1], &lat[1]) && to(0, h, &lon[2], &lat[2]) &&
                  to(w / 2, h / 2, &clon, &clat);
  SELENE_THROW_UNLESS(ok, "{}: cannot transform the DEM's corners to latitude/longitude", path);
  info->center_lat_deg = clat;
  info->center_lon_deg = clon;
  info->ground_width_m = GroundDistance(lat[0], lon[0], lat[1], lon[1], info->body_radius_m);
  info->ground_height_m = GroundDistance(lat[0], lon[0], lat[2], lon[2], info->body_radius_m);
}

// The local frame for a geographic DEM, as a PROJ string on the body
// sphere, with the centre at (0, 0). Near a pole: polar stereographic with
// true scale at the centre latitude, shifted by the centre's own projected
// coordinates (computed by PROJ through OGR); elsewhere an oblique
// stereographic, which is centred already.
std::string LocalFrame(const OGRSpatialReference& source, double lat0, double lon0, double radius,
                       const std::string& path) {
  if (std::abs(lat0) < 80.0) {
    return fmt::format("+proj=stere +lat_0={} +lon_0={} +k=1 +R={} +units=m +no_defs", lat0, lon0, radius);
  }
  const std::string polar = fmt::format("+proj=stere +lat_0={} +lat_ts={} +lon_0={} +R={} +units=m +no_defs",
                                        lat0 > 0 ? 90 : -90, lat0, lon0, radius);
  OGRSpatialReference target, geog;
  target.importFromProj4(polar.c_str());
  target.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  geog.CopyGeogCSFrom(&source);
  geog.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  std::unique_ptr<OGRCoordinateTransformation> ct(OGRCreateCoordinateTransformation(&geog, &target));
  double x = lon0, y = lat0;
  SELENE_THROW_UNLESS(ct && ct->Transform(1, &x, &y), "{}: cannot place the centre ({}, {}) in the polar frame", path,
                      lat0, lon0);
  return fmt::format("{} +x_0={} +y_0={}", polar, -x, -y);
}

// The local grid a reprojection makes: centre, spacing, half extent and
// posts per side, checked, before anything is read.
struct WarpPlan {
  double lat0 = 0, lon0 = 0, spacing = 0, half = 0;
  long posts = 0;
};

WarpPlan PlanWarp(GDALDataset* src, const std::string& path, const DemReadOptions& o, const DemInfo& info) {
  const GeoTransform g = ReadGeoTransform(src, path);
  const double lat0 = o.center_lat_deg.value_or(info.center_lat_deg);
  const double lon0 = o.center_lon_deg.value_or(info.center_lon_deg);
  SELENE_THROW_UNLESS(std::abs(lat0) <= 90.0, "{}: centre latitude {} is out of range -90..90", path, lat0);
  const double r = info.body_radius_m;
  double spacing = 0, half = 0;
  if (src->GetSpatialRef()->IsGeographic()) {
    const double span_lon = std::abs(g.gt[1]) * src->GetRasterXSize();
    const double span_lat = std::abs(g.gt[5]) * src->GetRasterYSize();
    // Default spacing: the source's finer direction at the centre (so no
    // direction is downsampled), but not below 1/16 of its meridional
    // resolution (near a pole, meridians converge).
    const double res_lat = std::abs(g.gt[5]) * kDeg * r;
    const double res_lon = std::abs(g.gt[1]) * kDeg * r * std::cos(lat0 * kDeg);
    spacing = o.spacing_m.value_or(std::max(std::min(res_lat, res_lon), res_lat / 16));
    if (o.half_extent_m) {
      half = *o.half_extent_m;
    } else {
      SELENE_THROW_UNLESS(span_lon <= 60.0 && span_lat <= 60.0,
                          "{}: the DEM spans {:.0f} x {:.0f} degrees; give a centre and a half extent to cut out a "
                          "local area",
                          path, span_lon, span_lat);
      half = 0.5 * std::max(span_lon * kDeg * r * std::cos(lat0 * kDeg), span_lat * kDeg * r);
    }
  } else {
    // a projected DEM asked into the local frame: its own pixel size and
    // its footprint on the body
    const double unit = src->GetSpatialRef()->GetLinearUnits();
    spacing = o.spacing_m.value_or(std::min(std::abs(g.gt[1]), std::abs(g.gt[5])) * unit);
    half = o.half_extent_m.value_or(0.5 * std::max(info.ground_width_m, info.ground_height_m));
  }
  SELENE_THROW_UNLESS(spacing > 0 && std::isfinite(spacing), "{}: post spacing must be positive", path);
  SELENE_THROW_UNLESS(half > spacing && half < 0.5 * std::numbers::pi * r,
                      "{}: half extent {} m must lie between the spacing and a quarter of the body's circumference",
                      path, half);
  const long posts = std::lround(2 * half / spacing);
  SELENE_THROW_UNLESS(posts <= 65536, "{}: {} posts per side is too many; raise the spacing", path, posts);
  return {lat0, lon0, spacing, half, posts};
}

Dem Reproject(GDALDataset* src, const std::string& path, const WarpPlan& plan, DemInfo info) {
  const double lat0 = plan.lat0, lon0 = plan.lon0, half = plan.half, r = info.body_radius_m;
  const std::string frame = LocalFrame(*src->GetSpatialRef(), lat0, lon0, r, path);
  const std::string te = fmt::format("{}", half), nte = fmt::format("{}", -half);
  const std::string ts = fmt::format("{}", plan.posts);
  std::vector<const char*> argv = {"-t_srs", frame.c_str(), "-te", nte.c_str(), nte.c_str(), te.c_str(), te.c_str(),
                                   "-ts", ts.c_str(), ts.c_str(), "-r", "bilinear", "-ot", "Float64", "-of", "MEM",
                                   "-dstnodata", "nan", nullptr};
  GdalErrors errors;
  std::unique_ptr<GDALWarpAppOptions, decltype(&GDALWarpAppOptionsFree)> opts(
      GDALWarpAppOptionsNew(const_cast<char**>(argv.data()), nullptr), &GDALWarpAppOptionsFree);
  SELENE_THROW_UNLESS(opts != nullptr, "{}: bad reprojection options: {}", path, errors.Last());
  GDALDatasetH src_h = GDALDataset::ToHandle(src);
  int usage_error = 0;
  GdalDataset warped(GDALDataset::FromHandle(GDALWarp("", nullptr, 1, &src_h, opts.get(), &usage_error)));
  SELENE_THROW_UNLESS(warped != nullptr || !errors.OutOfMemory(),
                      "out of memory while reprojecting {} to the local frame: needs {:.1f} MiB for a grid of {}x{} "
                      "posts: {}",
                      path,
                      Mib(static_cast<double>(plan.posts) * plan.posts * (kWarpedBytesPerPost + kWindowBytesPerPost)),
                      plan.posts, plan.posts, errors.Last());
  SELENE_THROW_UNLESS(warped != nullptr, "{}: reprojection to the local frame failed: {}", path, errors.Last());

  // gdalwarp moves raw values; the source band's scale and offset apply
  // once, when the warped band is read.
  warped->GetRasterBand(1)->SetScale(info.scale);
  warped->GetRasterBand(1)->SetOffset(info.offset);
  DemInfo winfo;
  HeightGrid grid = ReadBand(warped.get(), path, 1.0, &winfo);
  info.reprojected = true;
  char* wkt = nullptr;
  warped->GetSpatialRef()->exportToWkt(&wkt);
  info.crs_wkt = wkt ? wkt : "";
  CPLFree(wkt);
  info.center_lat_deg = lat0;
  info.center_lon_deg = lon0;
  return {std::move(grid), std::move(info)};
}

void FillHoles(HeightGrid* grid, double max_distance, const std::string& path) {
  const int w = grid->width(), h = grid->height();
  GDALDriver* mem = GetGDALDriverManager()->GetDriverByName("MEM");
  GdalErrors errors;
  GdalDataset z(mem->Create("", w, h, 1, GDT_Float32, nullptr));
  GdalDataset m(mem->Create("", w, h, 1, GDT_Byte, nullptr));
  const auto out_of_memory = [&] {
    return Error(fmt::format("out of memory while filling the holes of {}: needs {:.1f} MiB beside the grid of {}x{} "
                             "posts: {}",
                             path, Mib(static_cast<double>(grid->size()) * kFillBytesPerPost), w, h, errors.Last()));
  };
  if (!z || !m) {
    if (errors.OutOfMemory()) throw out_of_memory();
    throw Error(fmt::format("{}: hole filling failed: {}", path, errors.Last()));
  }
  std::vector<uint8_t> mask(grid->size());
  for (size_t k = 0; k < mask.size(); ++k) mask[k] = (grid->flags_data()[k] & kValid) ? 1 : 0;
  bool ok = z->GetRasterBand(1)->RasterIO(GF_Write, 0, 0, w, h, grid->data(), w, h, GDT_Float32, 0, 0) == CE_None &&
            m->GetRasterBand(1)->RasterIO(GF_Write, 0, 0, w, h, mask.data(), w, h, GDT_Byte, 0, 0) == CE_None;
  ok = ok && GDALFillNodata(z->GetRasterBand(1), m->GetRasterBand(1), max_distance, 0, 0, nullptr, nullptr,
                            nullptr) == CE_None;
  std::vector<float> filled(grid->size());
  ok = ok && z->GetRasterBand(1)->RasterIO(GF_Read, 0, 0, w, h, filled.data(), w, h, GDT_Float32, 0, 0) == CE_None;
  if (!ok && errors.OutOfMemory()) throw out_of_memory();
  SELENE_THROW_UNLESS(ok, "{}: hole filling failed: {}", path, errors.Last());
  for (size_t k = 0; k < filled.size(); ++k) {
    if (!mask[k] && std::isfinite(filled[k])) {
      grid->data()[k] = filled[k];
      grid->flags_data()[k] = kValid | kFilled;
    }
  }
}

GdalDataset OpenDem(const std::filesystem::path& path) {
  EnsureGdal();
  const std::string p = path.string();
  std::error_code ec;
  SELENE_THROW_UNLESS(std::filesystem::exists(path, ec), "{}: DEM file not found", p);
  SELENE_THROW_UNLESS(!std::filesystem::is_directory(path, ec), "{}: is a directory, not a DEM file", p);
  SELENE_THROW_UNLESS(std::filesystem::file_size(path, ec) > 0, "{}: the DEM file is empty", p);
  GdalErrors errors;
  GdalDataset ds(GDALDataset::FromHandle(
      GDALOpenEx(p.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY, nullptr, nullptr, nullptr)));
  SELENE_THROW_UNLESS(ds != nullptr, "{}: not a DEM that GDAL can read: {}", p,
                      errors.Last().empty() ? "unrecognised format" : errors.Last());
  SELENE_THROW_UNLESS(ds->GetRasterCount() >= 1, "{}: the file holds no raster band", p);
  return ds;
}

std::string Wkt(const OGRSpatialReference& srs) {
  char* wkt = nullptr;
  srs.exportToWkt(&wkt);
  std::string s = wkt ? wkt : "";
  CPLFree(wkt);
  return s;
}

// What the file says about itself: name, driver, size, CRS, footprint.
DemInfo SourceInfo(GDALDataset* ds, const OGRSpatialReference& srs, const std::string& p) {
  DemInfo info;
  info.path = p;
  info.driver = ds->GetDriver() ? ds->GetDriver()->GetDescription() : "";
  info.source_width = ds->GetRasterXSize();
  info.source_height = ds->GetRasterYSize();
  info.source_crs_wkt = Wkt(srs);
  FillFootprint(ds, srs, p, &info);
  return info;
}

// ReadDem on an open file; a reprojected DEM's source statistics are read
// in windows of at most the options' memory budget.
Dem ReadDemFrom(GDALDataset* ds, const std::string& p, const DemReadOptions& options) {
  const OGRSpatialReference* srs = RequireCrs(ds, p);
  DemInfo info = SourceInfo(ds, *srs, p);
  Dem dem;
  if (srs->IsGeographic() || options.local_frame) {
    const WarpPlan plan = PlanWarp(ds, p, options, info);
    // Source statistics (valid fraction, range) come from the source posts.
    DemInfo src_info = info;
    ScanValid(ds, p, options.memory_budget_bytes, &src_info);
    info.scale = src_info.scale;
    info.offset = src_info.offset;
    info.nodata = src_info.nodata;
    info.valid_fraction = src_info.valid_fraction;
    dem = Reproject(ds, p, plan, info);
    dem.info.min_z = src_info.min_z;
    dem.info.max_z = src_info.max_z;
  } else {
    const double unit = srs->GetLinearUnits();
    dem.grid = ReadBand(ds, p, unit, &info);
    info.crs_wkt = info.source_crs_wkt;
    dem.info = info;
  }
  if (options.fill_nodata) FillHoles(&dem.grid, options.fill_max_distance_posts, p);
  return dem;
}

// Refuses, before anything is read or written, a cache that cannot be
// stored: the index reads levels of at most 2^24 posts a side, and the
// level files must fit the free space of the output folder's file system
// (an old cache there is replaced, so its files count as free). Where the
// free space cannot be learnt, writing still fails with its own message.
void RequireCacheRoom(const std::string& p, const GridGeometry& g, int tile_size,
                      const std::filesystem::path& cache_dir) {
  namespace fs = std::filesystem;
  const double posts = static_cast<double>(g.width) * g.height;
  SELENE_THROW_UNLESS(g.width <= kMaxCacheSide && g.height <= kMaxCacheSide,
                      "{}: {}x{} posts: a terrain cache holds at most {} posts a side", p, g.width, g.height,
                      kMaxCacheSide);
  const double need = CacheFileBytes(g, tile_size);
  std::error_code ec;
  fs::path probe = fs::absolute(cache_dir, ec);
  if (ec) return;
  while (!fs::exists(probe, ec) && probe.has_parent_path() && probe != probe.parent_path()) probe = probe.parent_path();
  const fs::space_info space = fs::space(probe, ec);
  if (ec) return;
  double available = static_cast<double>(space.available);
  if (fs::is_directory(cache_dir, ec)) {
    for (const auto& e : fs::directory_iterator(cache_dir, ec)) {
      const std::string name = e.path().filename().string();
      if ((name.rfind("level_", 0) == 0 && e.path().extension() == ".bin") || name.rfind("index.json", 0) == 0)
        available += static_cast<double>(e.file_size(ec));
    }
  }
  SELENE_THROW_UNLESS(need <= available,
                      "{}: {}x{} posts ({:.4g} posts) with {}-post tiles: the terrain cache needs {} on disk, but {} "
                      "has {} available",
                      p, g.width, g.height, posts, tile_size, Bytes(need), probe.string(), Bytes(available));
}

// Tiles per read window of a streamed import: a whole row of tiles when it
// fits the budget, else as many tile columns as do. One tile (a window of
// (T+1)^2 posts, and the record the writer fills from it) is the least an
// import can work with: a smaller budget is refused up front.
int WindowTiles(const std::string& p, const GridGeometry& g, int tile_size, int64_t budget) {
  const auto rec = static_cast<int64_t>(TileRecordBytes(tile_size));
  const int64_t rows = std::min(tile_size, g.height - 1) + 1, first_cols = std::min(tile_size, g.width - 1) + 1;
  const int64_t least = kWindowBytesPerPost * rows * first_cols + rec;
  SELENE_THROW_UNLESS(least <= budget,
                      "{}: {}x{} posts: importing with {}-post tiles needs at least {} for a window of {}x{} posts "
                      "and a tile, more than the import's memory budget of {}; raise the budget (--memory-mb) or "
                      "lower the tile size",
                      p, g.width, g.height, tile_size, Bytes(static_cast<double>(least)), first_cols, rows,
                      Bytes(static_cast<double>(budget)));
  const int64_t cols = (budget - rec) / (kWindowBytesPerPost * rows);
  const int tiles_x = std::max(1, static_cast<int>((static_cast<int64_t>(g.width) - 1 + tile_size - 1) / tile_size));
  return static_cast<int>(std::clamp<int64_t>((cols - 1) / tile_size, 1, tiles_x));
}

}  // namespace

Dem ReadDemNative(const std::filesystem::path& path) {
  GdalDataset ds = OpenDem(path);
  Dem dem;
  dem.info.path = path.string();
  dem.info.driver = ds->GetDriver() ? ds->GetDriver()->GetDescription() : "";
  dem.info.source_width = ds->GetRasterXSize();
  dem.info.source_height = ds->GetRasterYSize();
  if (const OGRSpatialReference* srs = ds->GetSpatialRef()) {
    dem.info.source_crs_wkt = dem.info.crs_wkt = Wkt(*srs);
  }
  dem.grid = ReadBand(ds.get(), dem.info.path, 1.0, &dem.info);
  return dem;
}

Dem ReadDem(const std::filesystem::path& path, const DemReadOptions& options) {
  GdalDataset ds = OpenDem(path);
  return ReadDemFrom(ds.get(), path.string(), options);
}

DemInfo ImportDem(const std::filesystem::path& path, const std::filesystem::path& cache_dir,
                  const DemReadOptions& options, int tile_size) {
  const auto metadata = [&](const DemInfo& info) {
    CacheIndex meta;
    meta.crs_wkt = info.crs_wkt;
    meta.source = info.path;
    meta.filled = options.fill_nodata;
    meta.ground_width_m = info.ground_width_m;
    meta.ground_height_m = info.ground_height_m;
    return meta;
  };
  const std::string p = path.string();
  const int64_t memory_budget_bytes = options.memory_budget_bytes;
  SELENE_THROW_UNLESS(tile_size >= 8 && tile_size <= 4096, "tile size {} out of range 8..4096", tile_size);
  SELENE_THROW_UNLESS(memory_budget_bytes > 0, "{}: the import's memory budget must be positive ({} bytes given)", p,
                      memory_budget_bytes);
  GdalDataset ds = OpenDem(path);
  const OGRSpatialReference* srs = RequireCrs(ds.get(), p);
  DemInfo info = SourceInfo(ds.get(), *srs, p);
  const auto rec = static_cast<int64_t>(TileRecordBytes(tile_size));
  const bool reproject = srs->IsGeographic() || options.local_frame;
  if (reproject || options.fill_nodata) {
    // The grid is held whole: refuse up front what cannot fit the disk or
    // the budget -- the read (and, reprojected, gdalwarp's Float64 raster),
    // the hole filling beside the grid, or the grid with a full-width strip
    // being cut and the least tile cache the coarser levels need.
    GridGeometry g;
    g.width = info.source_width;
    g.height = info.source_height;
    if (reproject) g.width = g.height = static_cast<int>(PlanWarp(ds.get(), p, options, info).posts);
    RequireCacheRoom(p, g, tile_size, cache_dir);
    const double posts = static_cast<double>(g.width) * g.height;
    const double grid_bytes = posts * 5, strip_bytes = 5.0 * g.width * (tile_size + 1);
    const double need = std::max({posts * (kWindowBytesPerPost + (reproject ? kWarpedBytesPerPost : 0)),
                                  options.fill_nodata ? grid_bytes + posts * kFillBytesPerPost : 0.0,
                                  grid_bytes + strip_bytes + 3.0 * static_cast<double>(rec)});
    SELENE_THROW_UNLESS(need <= static_cast<double>(memory_budget_bytes),
                        "{}: {} holds the whole grid of {}x{} posts in memory: needs {}, more than the import's "
                        "memory budget of {}; raise the budget (--memory-mb){}",
                        p, reproject ? "reprojection to the local frame" : "hole filling", g.width, g.height,
                        Bytes(need), Bytes(static_cast<double>(memory_budget_bytes)),
                        reproject ? " or cut a smaller area or a coarser spacing" : "");
    try {
      const Dem dem = ReadDemFrom(ds.get(), p, options);
      ds.reset();
      WriteCache(dem.grid, metadata(dem.info), cache_dir, tile_size,
                 std::max<int64_t>(3 * rec, memory_budget_bytes - static_cast<int64_t>(grid_bytes + strip_bytes)));
      return dem.info;
    } catch (const std::bad_alloc&) {
      throw Error(fmt::format("out of memory while importing {} (a grid of {}x{} posts held whole): needs about {:.1f} "
                              "MiB (the import's memory budget is {:.0f} MiB; lower it, or free memory)",
                              p, g.width, g.height, Mib(need), Mib(static_cast<double>(memory_budget_bytes))));
    }
  }
  info.crs_wkt = info.source_crs_wkt;
  BandReader reader(ds.get(), p, srs->GetLinearUnits());
  reader.FillInfo(&info);
  reader.set_budget(memory_budget_bytes);
  const GridGeometry g = reader.geometry();
  RequireCacheRoom(p, g, tile_size, cache_dir);
  // Windows of a row of tiles, or of a block of tile columns when a row
  // would not fit the budget: the memory never grows with the width.
  const int block = WindowTiles(p, g, tile_size, memory_budget_bytes);
  CacheWriter writer(cache_dir, g, tile_size, memory_budget_bytes);
  CacheIndex index;
  try {
    for (int ty = 0; ty < writer.tile_rows(); ++ty) {
      const int j0 = ty * tile_size, rows = std::min(tile_size, g.height - 1 - j0) + 1;
      for (int tx0 = 0; tx0 < writer.tile_columns(); tx0 += block) {
        const int tiles = std::min(block, writer.tile_columns() - tx0), i0 = tx0 * tile_size;
        const int cols =
            static_cast<int>(std::min<int64_t>(static_cast<int64_t>(tiles) * tile_size, g.width - 1 - i0)) + 1;
        writer.AddTiles(ty, tx0, tiles, reader.ReadWindow(i0, cols, j0, rows));
      }
    }
    // the levels phase has the budget to itself: the windows and the
    // source's cached blocks go
    reader.Release();
    ds.reset();
    if (writer.valid_posts() == 0) {
      throw Error(fmt::format("{}: the DEM holds no valid post (all {}x{} are NoData)", p, info.source_width,
                              info.source_height));
    }
    try {
      index = writer.Finish(metadata(info));
    } catch (const std::bad_alloc&) {
      throw Error(fmt::format("out of memory while building the coarser levels of {} from {}: the tile cache takes up "
                              "to {:.0f} MiB (the import's memory budget; lower it, or free memory)",
                              cache_dir.string(), p, Mib(static_cast<double>(memory_budget_bytes))));
    }
  } catch (...) {
    // a half-written cache has no index and is of no use: remove what the
    // writer made (only that; the folder may hold the user's files)
    RemoveCacheFiles(cache_dir);
    throw;
  }
  info.valid_fraction = index.valid_fraction;
  info.min_z = index.min_z;
  info.max_z = index.max_z;
  return info;
}

struct GeoTiffWriter::Impl {
  std::string path;
  GridGeometry geometry;
  GdalDataset ds;
  std::vector<float> row;
};

GeoTiffWriter::GeoTiffWriter(const std::filesystem::path& path, const GridGeometry& g, const std::string& crs_wkt,
                             bool compress)
    : impl_(std::make_unique<Impl>()) {
  EnsureGdal();
  impl_->path = path.string();
  impl_->geometry = g;
  GDALDriver* gtiff = GetGDALDriverManager()->GetDriverByName("GTiff");
  std::vector<const char*> opts = {"TILED=YES", "BIGTIFF=IF_SAFER"};
  if (compress) {
    opts.push_back("COMPRESS=DEFLATE");
    opts.push_back("PREDICTOR=3");
  }
  opts.push_back(nullptr);
  GdalErrors errors;
  impl_->ds.reset(gtiff->Create(impl_->path.c_str(), g.width, g.height, 1, GDT_Float32, const_cast<char**>(opts.data())));
  SELENE_THROW_UNLESS(impl_->ds != nullptr, "{}: cannot create GeoTIFF: {}", impl_->path, errors.Last());
  double gt[6] = {g.origin_x - 0.5 * g.spacing_x, g.spacing_x, 0, g.origin_y + (g.height - 0.5) * g.spacing_y, 0,
                  -g.spacing_y};
  impl_->ds->SetGeoTransform(gt);
  if (!crs_wkt.empty()) impl_->ds->SetProjection(crs_wkt.c_str());
  impl_->ds->GetRasterBand(1)->SetNoDataValue(std::numeric_limits<double>::quiet_NaN());
  impl_->row.resize(g.width);
}

GeoTiffWriter::~GeoTiffWriter() = default;

void GeoTiffWriter::WriteRows(int j0, const HeightGrid& strip) {
  SELENE_DEMAND(impl_->ds != nullptr && strip.width() == impl_->geometry.width);
  const int h = impl_->geometry.height, w = impl_->geometry.width;
  GDALRasterBand* band = impl_->ds->GetRasterBand(1);
  GdalErrors errors;
  for (int r = 0; r < strip.height(); ++r) {
    const int j = j0 + r;
    for (int i = 0; i < w; ++i)
      impl_->row[i] = strip.valid(i, r) ? strip.z(i, r) : std::numeric_limits<float>::quiet_NaN();
    SELENE_THROW_UNLESS(
        band->RasterIO(GF_Write, 0, h - 1 - j, w, 1, impl_->row.data(), w, 1, GDT_Float32, 0, 0) == CE_None,
        "{}: write failed: {}", impl_->path, errors.Last());
  }
}

void GeoTiffWriter::Close() {
  if (!impl_->ds) return;
  GdalErrors errors;
  GDALClose(GDALDataset::ToHandle(impl_->ds.release()));
  SELENE_THROW_UNLESS(errors.Last().empty(), "{}: closing the GeoTIFF failed: {}", impl_->path, errors.Last());
}

void WriteGeoTiff(const HeightGrid& grid, const std::string& crs_wkt, const std::filesystem::path& path) {
  GeoTiffWriter writer(path, grid.geometry(), crs_wkt);
  writer.WriteRows(0, grid);
  writer.Close();
}

std::string LocalFrameWkt(double lat_deg, double lon_deg, double radius_m) {
  EnsureGdal();
  SELENE_THROW_UNLESS(std::abs(lat_deg) <= 90 && std::abs(lon_deg) <= 360 && radius_m > 0,
                      "local frame at ({}, {}) on radius {} m is out of range", lat_deg, lon_deg, radius_m);
  OGRSpatialReference geog;
  geog.importFromProj4(fmt::format("+proj=longlat +R={} +no_defs", radius_m).c_str());
  OGRSpatialReference frame;
  const std::string proj = LocalFrame(geog, lat_deg, lon_deg, radius_m, "local frame");
  SELENE_THROW_UNLESS(frame.importFromProj4(proj.c_str()) == OGRERR_NONE, "cannot build the local frame '{}'", proj);
  return Wkt(frame);
}

std::array<double, 2> GeographicToFrame(const std::string& crs_wkt, double lat_deg, double lon_deg) {
  EnsureGdal();
  SELENE_THROW_UNLESS(std::abs(lat_deg) <= 90 && std::abs(lon_deg) <= 360, "latitude {} / longitude {} out of range",
                      lat_deg, lon_deg);
  OGRSpatialReference frame;
  SELENE_THROW_UNLESS(frame.importFromWkt(crs_wkt.c_str()) == OGRERR_NONE && frame.IsProjected(),
                      "({}, {}): the terrain frame is not a projected CRS", lat_deg, lon_deg);
  OGRSpatialReference geog;
  geog.CopyGeogCSFrom(&frame);
  frame.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  geog.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  std::unique_ptr<OGRCoordinateTransformation> ct(OGRCreateCoordinateTransformation(&geog, &frame));
  double x = lon_deg, y = lat_deg;
  SELENE_THROW_UNLESS(ct && ct->Transform(1, &x, &y) && std::isfinite(x) && std::isfinite(y),
                      "({}, {}): cannot project the point into the terrain frame", lat_deg, lon_deg);
  return {x, y};
}

struct FrameGeography::Impl {
  OGRSpatialReference frame, geog;
  std::unique_ptr<OGRCoordinateTransformation> inverse, forward;
};

FrameGeography::FrameGeography(const std::string& crs_wkt) : impl_(std::make_unique<Impl>()) {
  EnsureGdal();
  SELENE_THROW_UNLESS(impl_->frame.importFromWkt(crs_wkt.c_str()) == OGRERR_NONE && impl_->frame.IsProjected(),
                      "the terrain frame is not a projected CRS");
  impl_->geog.CopyGeogCSFrom(&impl_->frame);
  impl_->frame.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  impl_->geog.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  impl_->inverse.reset(OGRCreateCoordinateTransformation(&impl_->frame, &impl_->geog));
  impl_->forward.reset(OGRCreateCoordinateTransformation(&impl_->geog, &impl_->frame));
  SELENE_THROW_UNLESS(impl_->inverse && impl_->forward, "cannot transform between the terrain frame and its body");
}

FrameGeography::~FrameGeography() = default;

std::array<double, 2> FrameGeography::ToGeographic(double x, double y) const {
  double lon = x, lat = y;
  if (!impl_->inverse->Transform(1, &lon, &lat)) return {NAN, NAN};
  return {lat, lon};
}

double FrameGeography::ConvergenceRad(double x, double y) const {
  // true north: the frame's direction of a small step north from the point
  const auto [lat, lon] = ToGeographic(x, y);
  if (!std::isfinite(lat)) return NAN;
  const double dlat = lat < 89.99 ? 1e-4 : -1e-4;  // at a pole: step the other way
  double px = lon, py = lat + dlat;
  if (!impl_->forward->Transform(1, &px, &py)) return NAN;
  const double sign = dlat > 0 ? 1.0 : -1.0;
  return std::atan2(sign * (px - x), sign * (py - y));
}

void WritePng(const std::vector<uint8_t>& rgb, int width, int height, const std::filesystem::path& path) {
  EnsureGdal();
  SELENE_DEMAND(rgb.size() == static_cast<size_t>(width) * height * 3);
  GDALDriver* mem = GetGDALDriverManager()->GetDriverByName("MEM");
  GDALDriver* png = GetGDALDriverManager()->GetDriverByName("PNG");
  GdalDataset img(mem->Create("", width, height, 3, GDT_Byte, nullptr));
  GdalErrors errors;
  int bands[] = {1, 2, 3};
  SELENE_THROW_UNLESS(img->RasterIO(GF_Write, 0, 0, width, height, const_cast<uint8_t*>(rgb.data()), width, height,
                                    GDT_Byte, 3, bands, 3, 3 * static_cast<GSpacing>(width), 1, nullptr) == CE_None,
                      "PNG encoding failed: {}", errors.Last());
  GdalDataset out(png->CreateCopy(path.string().c_str(), img.get(), FALSE, nullptr, nullptr, nullptr));
  SELENE_THROW_UNLESS(out != nullptr, "{}: cannot write PNG: {}", path.string(), errors.Last());
}

}  // namespace selene::terrain
