#include "selene/render/time_warp.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "selene/runtime/check.h"

namespace selene::render {

namespace {

constexpr float kWarpSky = std::numeric_limits<float>::infinity();

// A source sample is hidden there (a disocclusion's background behind a
// nearer surface) when the source's own depth is nearer than this fraction
// of the depth expected.
constexpr double kWarpOccludedRatio = 0.97;

struct WarpSampler {
  const Frame& src;
  const Intrinsics& k;
  // bilinear rgb at image coordinates (u, v) (pixel centres at half-integers), clamped to the edges
  void Rgb(double u, double v, uint8_t* out) const {
    const double x = std::clamp(u - 0.5, 0.0, static_cast<double>(src.width - 1));
    const double y = std::clamp(v - 0.5, 0.0, static_cast<double>(src.height - 1));
    const int x0 = std::min(static_cast<int>(x), src.width - 2 < 0 ? 0 : src.width - 2);
    const int y0 = std::min(static_cast<int>(y), src.height - 2 < 0 ? 0 : src.height - 2);
    const int x1 = std::min(x0 + 1, src.width - 1), y1 = std::min(y0 + 1, src.height - 1);
    const double fx = x - x0, fy = y - y0;
    const uint8_t* a = &src.rgb[(static_cast<size_t>(y0) * src.width + x0) * 3];
    const uint8_t* b = &src.rgb[(static_cast<size_t>(y0) * src.width + x1) * 3];
    const uint8_t* c = &src.rgb[(static_cast<size_t>(y1) * src.width + x0) * 3];
    const uint8_t* d = &src.rgb[(static_cast<size_t>(y1) * src.width + x1) * 3];
    for (int ch = 0; ch < 3; ++ch) {
      const double top = a[ch] + fx * (b[ch] - a[ch]), bottom = c[ch] + fx * (d[ch] - c[ch]);
      out[ch] = static_cast<uint8_t>(top + fy * (bottom - top) + 0.5);
    }
  }
  // the source's depth at the pixel containing (u, v); NaN outside
  float Depth(double u, double v) const {
    if (!(u >= 0 && v >= 0 && u < src.width && v < src.height)) return std::numeric_limits<float>::quiet_NaN();
    return src.depth[static_cast<size_t>(static_cast<int>(v)) * src.width + static_cast<int>(u)];
  }
};

}  // namespace

void TimeWarp::Warp(const Frame& src, const Camera& src_camera, const Camera& dst_camera, Frame* out,
                    WarpStats* stats) {
  const auto t0 = std::chrono::steady_clock::now();
  const Intrinsics& ks = src_camera.intrinsics;
  const Intrinsics& kd = dst_camera.intrinsics;
  const size_t ns = static_cast<size_t>(src.width) * src.height;
  SELENE_THROW_UNLESS(src.width == ks.width && src.height == ks.height,
                      "time warp: the frame is {}x{}, its camera {}x{}", src.width, src.height, ks.width, ks.height);
  SELENE_THROW_UNLESS(src.rgb.size() == 3 * ns && src.depth.size() == ns,
                      "time warp: the source frame needs its rgb and depth (FrameRequest::depth)");
  kd.Validate();
  const int w = kd.width, h = kd.height;
  const size_t nd = static_cast<size_t>(w) * h;
  out->width = w;
  out->height = h;
  out->rgb.assign(3 * nd, 0);
  out->radiance.clear();
  out->sun_visibility.clear();
  out->position.clear();
  out->depth.clear();
  out->stats = {};
  // source camera -> target camera: p_d = R p_s + t
  const Eigen::Isometry3d rel = dst_camera.camera_to_world.inverse() * src_camera.camera_to_world;
  const Eigen::Matrix3d R = rel.linear();
  const Eigen::Vector3d t = rel.translation();
  const Eigen::Matrix3d Rt = R.transpose();
  const Eigen::Vector3d tt = Rt * t;

  // 1. forward: the target's depth image
  zbuf_.assign(nd, -1.0f);
  ray_x_.resize(src.width);
  for (int i = 0; i < src.width; ++i) ray_x_[i] = static_cast<float>((i + 0.5 - ks.cx) / ks.fx);
  for (int j = 0; j < src.height; ++j) {
    const double ry = (j + 0.5 - ks.cy) / ks.fy;
    const Eigen::Vector3d base = R.col(1) * ry + R.col(2);
    const float* depth = &src.depth[static_cast<size_t>(j) * src.width];
    for (int i = 0; i < src.width; ++i) {
      const Eigen::Vector3d dir = base + R.col(0) * static_cast<double>(ray_x_[i]);  // R r
      const float z = depth[i];
      const bool sky = !(z < kWarpSky);
      const Eigen::Vector3d p = sky ? dir : Eigen::Vector3d(static_cast<double>(z) * dir + t);
      if (!(p.z() > 1e-6)) continue;
      const double inv = 1 / p.z();
      const double u = kd.fx * p.x() * inv + kd.cx, v = kd.fy * p.y() * inv + kd.cy;
      if (!(u >= 0 && v >= 0 && u < w && v < h)) continue;
      const size_t k = static_cast<size_t>(static_cast<int>(v)) * w + static_cast<int>(u);
      const float zd = sky ? kWarpSky : static_cast<float>(p.z());
      if (zbuf_[k] < 0 || zd < zbuf_[k]) zbuf_[k] = zd;
    }
  }

  // 2. backward: colour from the source at each covered pixel's depth
  const WarpSampler sampler{src, ks};
  // the source image point of target pixel (i, j) at depth z; false behind the source camera
  const auto to_source = [&](int i, int j, float z, double* us, double* vs, double* zs) {
    const Eigen::Vector3d rd((i + 0.5 - kd.cx) / kd.fx, (j + 0.5 - kd.cy) / kd.fy, 1);
    const Eigen::Vector3d p = z < kWarpSky ? Eigen::Vector3d(static_cast<double>(z) * (Rt * rd) - tt) : Eigen::Vector3d(Rt * rd);
    if (!(p.z() > 1e-6)) return false;
    *us = ks.fx * p.x() / p.z() + ks.cx;
    *vs = ks.fy * p.y() / p.z() + ks.cy;
    *zs = p.z();
    return true;
  };
  holes_.clear();
  size_t covered = 0;
  for (int j = 0; j < h; ++j) {
    for (int i = 0; i < w; ++i) {
      const size_t k = static_cast<size_t>(j) * w + i;
      const float z = zbuf_[k];
      if (z < 0) {
        holes_.push_back(static_cast<int32_t>(k));
        continue;
      }
      ++covered;
      double us, vs, zs;
      if (to_source(i, j, z, &us, &vs, &zs)) sampler.Rgb(us, vs, &out->rgb[3 * k]);
    }
  }

  // 3. holes, ring by ring from their farthest covered neighbour: its depth,
  // and the source's colour there unless a nearer surface hides that point
  // in the source (a disocclusion: the neighbour's colour then)
  const int64_t hole_count = static_cast<int64_t>(holes_.size());
  int rings = 0;
  struct Fill {
    int32_t at, from;
  };
  std::vector<Fill> fills;
  while (!holes_.empty()) {
    fills.clear();
    next_.clear();
    for (const int32_t k : holes_) {
      const int i = k % w, j = k / w;
      // the row first (left or right: the farther), then the column, so a
      // strip the border or an occluder leaves is filled along the rows
      int32_t best = -1;
      float best_z = -1;
      const auto consider = [&](int x, int y) {
        if (x < 0 || x >= w || y < 0 || y >= h) return;
        const int32_t n = y * w + x;
        if (zbuf_[n] > best_z) {
          best_z = zbuf_[n];
          best = n;
        }
      };
      consider(i - 1, j);
      consider(i + 1, j);
      if (best_z < 0) {
        consider(i, j - 1);
        consider(i, j + 1);
      }
      if (best < 0 || best_z < 0)
        next_.push_back(k);
      else
        fills.push_back({k, best});
    }
    if (fills.empty()) break;  // nothing covered at all
    ++rings;
    for (const Fill& f : fills) {
      const float z = zbuf_[f.from];
      zbuf_[f.at] = z;
      const int i = f.at % w, j = f.at / w;
      double us, vs, zs;
      bool sampled = false;
      if (to_source(i, j, z, &us, &vs, &zs) && us >= 0 && vs >= 0 && us < src.width && vs < src.height) {
        const float there = sampler.Depth(us, vs);
        if (!(z < kWarpSky) || !(there < kWarpOccludedRatio * zs)) {
          sampler.Rgb(us, vs, &out->rgb[3 * static_cast<size_t>(f.at)]);
          sampled = true;
        }
      }
      if (!sampled)
        std::copy_n(&out->rgb[3 * static_cast<size_t>(f.from)], 3, &out->rgb[3 * static_cast<size_t>(f.at)]);
    }
    holes_.swap(next_);
  }
  if (stats) {
    stats->covered_fraction = static_cast<double>(covered) / static_cast<double>(nd);
    stats->holes = hole_count;
    stats->fill_rings = rings;
    stats->ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  }
}

}  // namespace selene::render
