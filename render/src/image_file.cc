#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "selene/render/renderer.h"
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

}  // namespace selene::render
