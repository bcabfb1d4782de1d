#include "selene/render/time_warp.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include <time.h>

#include "selene/runtime/check.h"

namespace selene::render {

namespace {

double WarpThreadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

constexpr float kWarpSky = std::numeric_limits<float>::infinity();

// A source sample is hidden there (a disocclusion's background behind a
// nearer surface) when the source's own depth is nearer than this fraction
// of the depth expected.
constexpr double kWarpOccludedRatio = 0.97;

struct WarpSampler {
  const Frame& src;
  // raw copies: the 8-bit stores of the warp may alias anything, so members
  // behind a reference would be loaded again after each
  const uint8_t* data = src.rgb.data();
  const size_t stride = static_cast<size_t>(src.width) * 3;
  // the largest x, y that keep both taps inside (the image is 2 x 2 at least)
  float max_x = static_cast<float>(src.width) - 1.001f, max_y = static_cast<float>(src.height) - 1.001f;
  // bilinear rgb at image coordinates (u, v) (pixel centres at half-integers), clamped to the edges;
  // 8-bit weights, integer arithmetic (exact at pixel centres)
  void Rgb(float u, float v, uint8_t* out) const {
    const float x = std::clamp(u - 0.5f, 0.0f, max_x), y = std::clamp(v - 0.5f, 0.0f, max_y);
    const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
    const int wx = static_cast<int>((x - static_cast<float>(x0)) * 256.0f + 0.5f);
    const int wy = static_cast<int>((y - static_cast<float>(y0)) * 256.0f + 0.5f);
    const uint8_t* p0 = data + static_cast<size_t>(y0) * stride + static_cast<size_t>(x0) * 3;
    const uint8_t* p1 = p0 + stride;
    for (int ch = 0; ch < 3; ++ch) {
      const int top = p0[ch] * (256 - wx) + p0[ch + 3] * wx, bottom = p1[ch] * (256 - wx) + p1[ch + 3] * wx;
      out[ch] = static_cast<uint8_t>((top * (256 - wy) + bottom * wy + 32768) >> 16);
    }
  }
  // the source's depth at the pixel containing (u, v); NaN outside
  float Depth(float u, float v) const {
    if (!(u >= 0 && v >= 0 && u < src.width && v < src.height)) return std::numeric_limits<float>::quiet_NaN();
    return src.depth[static_cast<size_t>(static_cast<int>(v)) * src.width + static_cast<int>(u)];
  }
};

}  // namespace

void TimeWarp::Warp(const Frame& src, const Camera& src_camera, const Camera& dst_camera, Frame* out,
                    WarpStats* stats) {
  const auto t0 = std::chrono::steady_clock::now();
  const double cpu0 = WarpThreadCpuMs();
  const Intrinsics& ks = src_camera.intrinsics;
  const Intrinsics& kd = dst_camera.intrinsics;
  const size_t ns = static_cast<size_t>(src.width) * src.height;
  SELENE_THROW_UNLESS(src.width == ks.width && src.height == ks.height,
                      "time warp: the frame is {}x{}, its camera {}x{}", src.width, src.height, ks.width, ks.height);
  SELENE_THROW_UNLESS(src.width >= 2 && src.height >= 2, "time warp: a {}x{} source is under 2x2", src.width,
                      src.height);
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

  // 1. forward: the target's depth image. Per source row the rays are
  // base + i step (R applied once a row), in float: a pixel is a few
  // multiply-adds and one division.
  zbuf_.assign(nd, -1.0f);
  const Eigen::Matrix3f Rf = R.cast<float>(), Rtf = Rt.cast<float>();
  const Eigen::Vector3f tf = t.cast<float>(), ttf = tt.cast<float>();
  const float dfx = static_cast<float>(kd.fx), dfy = static_cast<float>(kd.fy);
  const float dcx = static_cast<float>(kd.cx), dcy = static_cast<float>(kd.cy);
  const float fw = static_cast<float>(w), fh = static_cast<float>(h);
  {
    const Eigen::Vector3f step = Rf.col(0) / static_cast<float>(ks.fx);
    for (int j = 0; j < src.height; ++j) {
      const float ry = static_cast<float>((j + 0.5 - ks.cy) / ks.fy);
      const Eigen::Vector3f row = Rf.col(1) * ry + Rf.col(2) + Rf.col(0) * static_cast<float>((0.5 - ks.cx) / ks.fx);
      const float* depth = &src.depth[static_cast<size_t>(j) * src.width];
      for (int i = 0; i < src.width; ++i) {
        const float fi = static_cast<float>(i);
        const float dx = row.x() + fi * step.x(), dy = row.y() + fi * step.y(), dz = row.z() + fi * step.z();
        const float z = depth[i];
        const bool sky = !(z < kWarpSky);
        const float px = sky ? dx : z * dx + tf.x(), py = sky ? dy : z * dy + tf.y(), pz = sky ? dz : z * dz + tf.z();
        if (!(pz > 1e-6f)) continue;
        const float inv = 1.0f / pz;
        const float u = dfx * px * inv + dcx, v = dfy * py * inv + dcy;
        if (!(u >= 0 && v >= 0 && u < fw && v < fh)) continue;
        const size_t k = static_cast<size_t>(v) * w + static_cast<size_t>(u);
        const float zd = sky ? kWarpSky : pz;
        if (zbuf_[k] < 0 || zd < zbuf_[k]) zbuf_[k] = zd;
      }
    }
  }

  // 2. backward: colour from the source at each covered pixel's depth
  const WarpSampler sampler{src};
  const float sfx = static_cast<float>(ks.fx), sfy = static_cast<float>(ks.fy);
  const float scx = static_cast<float>(ks.cx), scy = static_cast<float>(ks.cy);
  const Eigen::Vector3f back_step = Rtf.col(0) / dfx;
  // the source image point of target pixel (i, j) at depth z; false behind the source camera
  const auto to_source = [&](int i, int j, float z, float* us, float* vs, float* zs) {
    const float xd = (static_cast<float>(i) + 0.5f - dcx) / dfx, yd = (static_cast<float>(j) + 0.5f - dcy) / dfy;
    const Eigen::Vector3f q = Rtf.col(0) * xd + Rtf.col(1) * yd + Rtf.col(2);
    const Eigen::Vector3f p = z < kWarpSky ? Eigen::Vector3f(z * q - ttf) : q;
    if (!(p.z() > 1e-6f)) return false;
    *us = sfx * p.x() / p.z() + scx;
    *vs = sfy * p.y() / p.z() + scy;
    *zs = p.z();
    return true;
  };
  holes_.clear();
  size_t covered = 0;
  for (int j = 0; j < h; ++j) {
    const float yd = (static_cast<float>(j) + 0.5f - dcy) / dfy;
    const Eigen::Vector3f row = Rtf.col(1) * yd + Rtf.col(2) + Rtf.col(0) * ((0.5f - dcx) / dfx);
    const float* zrow = zbuf_.data() + static_cast<size_t>(j) * w;
    uint8_t* orow = out->rgb.data() + static_cast<size_t>(j) * w * 3;
    for (int i = 0; i < w; ++i) {
      const size_t k = static_cast<size_t>(j) * w + i;
      const float z = zrow[i];
      if (z < 0) {
        holes_.push_back(static_cast<int32_t>(k));
        continue;
      }
      ++covered;
      const float fi = static_cast<float>(i);
      const float qx = row.x() + fi * back_step.x(), qy = row.y() + fi * back_step.y(), qz = row.z() + fi * back_step.z();
      const bool sky = !(z < kWarpSky);
      const float px = sky ? qx : z * qx - ttf.x(), py = sky ? qy : z * qy - ttf.y(), pz = sky ? qz : z * qz - ttf.z();
      if (!(pz > 1e-6f)) continue;
      const float inv = 1.0f / pz;
      sampler.Rgb(sfx * px * inv + scx, sfy * py * inv + scy, orow + 3 * static_cast<size_t>(i));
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
      float us, vs, zs;
      bool sampled = false;
      if (to_source(i, j, z, &us, &vs, &zs) && us >= 0 && vs >= 0 && us < static_cast<float>(src.width) &&
          vs < static_cast<float>(src.height)) {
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
    stats->cpu_ms = WarpThreadCpuMs() - cpu0;
  }
}

}  // namespace selene::render
