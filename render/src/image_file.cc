#include "selene/render/image_file.h"

#include <algorithm>
#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "selene/runtime/check.h"

namespace selene::render {
namespace {

void Write(const std::filesystem::path& file, const cv::Mat& img, const char* what) {
  bool ok = false;
  try {
    ok = cv::imwrite(file.string(), img);
  } catch (const cv::Exception& e) {
    throw Error(fmt::format("{}: cannot write the {}: {}", file.string(), what, e.what()));
  }
  SELENE_THROW_UNLESS(ok, "{}: cannot write the {}", file.string(), what);
}

}  // namespace

void WriteImage(const std::filesystem::path& file, const Frame& frame) {
  const std::string ext = file.extension().string();
  SELENE_THROW_UNLESS(ext == ".png" || ext == ".jpg" || ext == ".jpeg", "{}: unknown image type (use .png or .jpg)",
                      file.string());
  SELENE_THROW_UNLESS(frame.rgb.size() == static_cast<size_t>(frame.width) * frame.height * 3,
                      "{}: the frame has no 8-bit image", file.string());
  // the frame is RGB; OpenCV's codecs take BGR
  cv::Mat bgr;
  cv::cvtColor(cv::Mat(frame.height, frame.width, CV_8UC3, const_cast<uint8_t*>(frame.rgb.data())), bgr,
               cv::COLOR_RGB2BGR);
  Write(file, bgr, "image");
}

void WriteRadiance(const std::filesystem::path& file, const Frame& frame) {
  SELENE_THROW_UNLESS(frame.radiance.size() == static_cast<size_t>(frame.width) * frame.height,
                      "{}: the frame has no radiance (request it)", file.string());
  Write(file, cv::Mat(frame.height, frame.width, CV_32FC1, const_cast<float*>(frame.radiance.data())), "radiance");
}

namespace {

std::string Jpeg(const cv::Mat& img, int quality) {
  // OpenCV builds its codec registry on first use, in a function-local
  // static of its own library; the other view's render thread then reads
  // it through the static's inline guard check, an ordering that is real
  // but invisible to ThreadSanitizer (OpenCV is not instrumented). The
  // first encode happens inside this static of Selene's instead, whose
  // guard both threads take, so the hand-off is seen.
  static const bool codecs_ready = [] {
    std::vector<uchar> warm;
    return cv::imencode(".jpg", cv::Mat(8, 8, CV_8UC3, cv::Scalar::all(0)), warm);
  }();
  (void)codecs_ready;
  std::vector<uchar> out;
  cv::imencode(".jpg", img, out, {cv::IMWRITE_JPEG_QUALITY, quality});
  return std::string(out.begin(), out.end());
}

// An image's pixels as OpenCV takes them: the image is RGB, OpenCV's codecs
// read BGR (the overlays' colours would swap: the yellow path shown cyan)
cv::Mat Bgr(int width, int height, const std::vector<uint8_t>& rgb) {
  cv::Mat bgr;
  cv::cvtColor(cv::Mat(height, width, CV_8UC3, const_cast<uint8_t*>(rgb.data())), bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

}  // namespace

std::string EncodeJpeg(int width, int height, const std::vector<uint8_t>& rgb, int quality) {
  return Jpeg(Bgr(width, height, rgb), quality);
}

std::string EncodeJpeg(const Frame& frame, int quality) {
  return EncodeJpeg(frame.width, frame.height, frame.rgb, quality);
}

std::string EncodeCaptionedJpeg(const Frame& frame, const std::vector<std::string>& caption, int quality) {
  if (caption.empty()) return EncodeJpeg(frame, quality);
  cv::Mat img = Bgr(frame.width, frame.height, frame.rgb);
  const double scale = std::max(0.3, frame.height / 900.0);
  const int line_h = static_cast<int>(std::lround(26 * scale)) + 4;
  int width = 0;
  for (const auto& l : caption) {
    int base = 0;
    width = std::max(width, cv::getTextSize(l, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &base).width);
  }
  const cv::Rect band(0, 0, std::min(img.cols, width + 12), std::min(img.rows, line_h * static_cast<int>(caption.size()) + 6));
  img(band) *= 0.35;
  for (size_t k = 0; k < caption.size(); ++k)
    cv::putText(img, caption[k], {6, static_cast<int>(line_h * (k + 1))}, cv::FONT_HERSHEY_SIMPLEX, scale,
                cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  return Jpeg(img, quality);
}

bool ShrinkJpeg(std::string* jpeg, size_t max_bytes) {
  cv::Mat img = cv::imdecode(std::vector<uchar>(jpeg->begin(), jpeg->end()), cv::IMREAD_COLOR);
  for (int q = 60; q >= 10 && !img.empty(); q -= 15) {
    std::vector<uchar> out;
    cv::imencode(".jpg", img, out, {cv::IMWRITE_JPEG_QUALITY, q});
    if (out.size() <= max_bytes) {
      jpeg->assign(out.begin(), out.end());
      return true;
    }
  }
  return false;
}

}  // namespace selene::render
