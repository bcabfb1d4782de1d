// JPEG bytes of frames (render/src/image_file.cc), read back through
// OpenCV's decoder: the channels stay in their order, a caption darkens its
// band and nothing else, and a re-encode fits the size asked for or says it
// cannot.
#include "selene/render/image_file.h"

#include <cstdlib>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

namespace selene::render {
namespace {

Frame Filled(int w, int h, uint8_t r, uint8_t g, uint8_t b) {
  Frame f;
  f.width = w;
  f.height = h;
  for (int k = 0; k < w * h; ++k) f.rgb.insert(f.rgb.end(), {r, g, b});
  return f;
}

cv::Mat Decode(const std::string& jpeg) {
  return cv::imdecode(std::vector<uchar>(jpeg.begin(), jpeg.end()), cv::IMREAD_COLOR);  // BGR
}

// Mean of a channel (BGR index) over a rectangle.
double Mean(const cv::Mat& img, const cv::Rect& r, int channel) { return cv::mean(img(r))[channel]; }

TEST(ImageFile, JpegKeepsTheFramesColoursInTheirChannels) {
  const std::string jpeg = EncodeJpeg(Filled(64, 48, 230, 120, 20), 90);
  ASSERT_GT(jpeg.size(), 4u);
  EXPECT_EQ(static_cast<uint8_t>(jpeg[0]), 0xFF);  // SOI
  EXPECT_EQ(static_cast<uint8_t>(jpeg[1]), 0xD8);
  const cv::Mat img = Decode(jpeg);
  ASSERT_EQ(img.cols, 64);
  ASSERT_EQ(img.rows, 48);
  const cv::Rect all(0, 0, 64, 48);
  EXPECT_NEAR(Mean(img, all, 2), 230, 3);  // red
  EXPECT_NEAR(Mean(img, all, 1), 120, 3);
  EXPECT_NEAR(Mean(img, all, 0), 20, 3);   // blue
  // any RGB image the same way
  const Frame f = Filled(16, 16, 0, 0, 255);
  EXPECT_NEAR(cv::mean(Decode(EncodeJpeg(16, 16, f.rgb, 90)))[0], 255, 3);
}

TEST(ImageFile, CaptionDarkensItsBandOnly) {
  const Frame f = Filled(320, 240, 200, 200, 200);
  EXPECT_EQ(EncodeCaptionedJpeg(f, {}, 90), EncodeJpeg(f, 90));
  const cv::Mat img = Decode(EncodeCaptionedJpeg(f, {"t = 12.0 s", "predicted"}, 90));
  ASSERT_FALSE(img.empty());
  // the band: 35 % of the grey, with white text in it; the rest untouched
  const double band = Mean(img, cv::Rect(0, 0, 40, 30), 1);
  EXPECT_LT(band, 0.6 * 200);
  EXPECT_GT(band, 0.35 * 200 - 5);
  EXPECT_NEAR(Mean(img, cv::Rect(160, 120, 160, 120), 1), 200, 3);
}

TEST(ImageFile, ShrinkFitsTheSizeOrLeavesTheImage) {
  Frame f = Filled(256, 256, 0, 0, 0);
  std::mt19937 rng(7);
  for (uint8_t& v : f.rgb) v = static_cast<uint8_t>(rng() & 0xff);  // noise: large at any quality
  const std::string original = EncodeJpeg(f, 95);
  std::string jpeg = original;
  ASSERT_TRUE(ShrinkJpeg(&jpeg, original.size() / 2));
  EXPECT_LE(jpeg.size(), original.size() / 2);
  EXPECT_EQ(Decode(jpeg).cols, 256);
  jpeg = original;
  EXPECT_FALSE(ShrinkJpeg(&jpeg, 100));
  EXPECT_EQ(jpeg, original);
  std::string junk = "not a jpeg";
  EXPECT_FALSE(ShrinkJpeg(&junk, 1000));
  EXPECT_EQ(junk, "not a jpeg");
}

}  // namespace
}  // namespace selene::render
