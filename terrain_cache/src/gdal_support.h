// Private GDAL helpers of the terrain module (never in a public header).
#pragma once

#include <cpl_error.h>
#include <gdal_priv.h>

#include <memory>
#include <string>

namespace selene::terrain {

inline void EnsureGdal() {
  static const bool registered = [] {
    GDALAllRegister();
    // A small block cache: imports stream, and memory belongs to the tile cache.
    GDALSetCacheMax64(64LL << 20);
    return true;
  }();
  (void)registered;
}

struct GdalClose {
  void operator()(GDALDataset* ds) const { GDALClose(GDALDataset::ToHandle(ds)); }
};
using GdalDataset = std::unique_ptr<GDALDataset, GdalClose>;

// Captures GDAL's error messages on this thread while alive, instead of
// letting GDAL print them; Last() gives the latest failure's text.
class GdalErrors {
 public:
  GdalErrors() { CPLPushErrorHandlerEx(&Handler, this); }
  ~GdalErrors() { CPLPopErrorHandler(); }
  GdalErrors(const GdalErrors&) = delete;
  GdalErrors& operator=(const GdalErrors&) = delete;
  const std::string& Last() const { return last_; }

 private:
  static void CPL_STDCALL Handler(CPLErr cls, CPLErrorNum, const char* msg) {
    auto* self = static_cast<GdalErrors*>(CPLGetErrorHandlerUserData());
    if (self && cls >= CE_Failure) self->last_ = msg ? msg : "";
  }
  std::string last_;
};

}  // namespace selene::terrain
