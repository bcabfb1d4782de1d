// Private GDAL helpers of the terrain module (never in a public header).
#pragma once

#include <cpl_error.h>
#include <gdal_priv.h>

#include <algorithm>
#include <cctype>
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
  // Whether a failure was GDAL running out of memory: its error number, or
  // a message that says so (drivers report a failed allocation either way),
  // so that it is never taken for a damaged file.
  bool OutOfMemory() const { return out_of_memory_; }

 private:
  static bool SaysOutOfMemory(std::string text) {
    std::transform(text.begin(), text.end(), text.begin(), [](unsigned char c) { return std::tolower(c); });
    for (const char* words : {"out of memory", "cannot allocate", "can't allocate", "failed to allocate",
                              "unable to allocate", "memory allocation failed"})
      if (text.find(words) != std::string::npos) return true;
    return false;
  }
  static void CPL_STDCALL Handler(CPLErr cls, CPLErrorNum num, const char* msg) {
    auto* self = static_cast<GdalErrors*>(CPLGetErrorHandlerUserData());
    if (!self || cls < CE_Failure) return;
    self->last_ = msg ? msg : "";
    self->out_of_memory_ = self->out_of_memory_ || num == CPLE_OutOfMemory || SaysOutOfMemory(self->last_);
  }
  std::string last_;
  bool out_of_memory_ = false;
};

}  // namespace selene::terrain
