// Bounded decoding: the header's size is read and checked before any decoding.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "cmhanet/core/errors.hpp"
#include "cmhanet/io/image_codec.hpp"
#include "test_helpers.hpp"

using namespace cmhanet;

namespace {

std::vector<uint8_t> encode(const std::string& ext, const cv::Mat& image) {
  std::vector<uint8_t> bytes;
  cv::imencode(ext, image, bytes);
  return bytes;
}

void putBigEndian(std::vector<uint8_t>& bytes, size_t at, uint32_t value, int count) {
  for (int k = 0; k < count; ++k) bytes[at + k] = static_cast<uint8_t>(value >> (8 * (count - 1 - k)));
}

/// The PNG with its IHDR claiming width x height (the CRC no longer matches, as in an attack).
std::vector<uint8_t> lyingPng(uint32_t width, uint32_t height) {
  std::vector<uint8_t> png = encode(".png", cv::Mat(8, 8, CV_8UC1, cv::Scalar(9)));
  putBigEndian(png, 16, width, 4);
  putBigEndian(png, 20, height, 4);
  return png;
}

std::vector<uint8_t> lyingJpeg(uint32_t width, uint32_t height) {
  std::vector<uint8_t> jpeg = encode(".jpg", cv::Mat(8, 8, CV_8UC3, cv::Scalar(1, 2, 3)));
  for (size_t k = 2; k + 9 < jpeg.size(); ++k)
    if (jpeg[k] == 0xFF && jpeg[k + 1] == 0xC0) {
      putBigEndian(jpeg, k + 5, height, 2);
      putBigEndian(jpeg, k + 7, width, 2);
      return jpeg;
    }
  ADD_FAILURE() << "no SOF0 marker in OpenCV's JPEG";
  return jpeg;
}

std::string message(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST(ImageCodec, ReadsTheSizeFromPngAndJpegHeaders) {
  const RgbdFrame frame = test::shippedFrame(100);
  const std::vector<uint8_t> png = encode(".png", frame.depth), jpeg = encode(".jpg", frame.color);
  const ImageHeader p = readImageHeader(png.data(), png.size(), "depth");
  EXPECT_EQ(p.format, ImageHeader::Format::Png);
  EXPECT_EQ(p.width, 640u);
  EXPECT_EQ(p.height, 480u);
  EXPECT_EQ(p.bit_depth, 16);
  EXPECT_EQ(p.channels, 1);
  const ImageHeader j = readImageHeader(jpeg.data(), jpeg.size(), "colour");
  EXPECT_EQ(j.format, ImageHeader::Format::Jpeg);
  EXPECT_EQ(j.width, 640u);
  EXPECT_EQ(j.height, 480u);
  EXPECT_EQ(j.channels, 3);
  const cv::Mat back = decodeImage(png, "depth", {}, cv::IMREAD_UNCHANGED);
  EXPECT_EQ(cv::norm(back, frame.depth, cv::NORM_INF), 0.0);
}

TEST(ImageCodec, HeadersThatClaimHugeImagesAreRefusedBeforeDecoding) {
  // A few dozen bytes that claim 60000 x 60000 would make OpenCV throw from imdecode.
  for (const auto& bytes : {lyingPng(60000, 60000), lyingJpeg(60000, 60000)}) {
    const std::string why = message([&] { decodeImage(bytes, "rgb/image/compressed.data"); });
    EXPECT_NE(why.find("rgb/image/compressed.data"), std::string::npos) << why;
    EXPECT_NE(why.find("60000x60000"), std::string::npos) << why;
    EXPECT_NE(why.find("max_image_pixels"), std::string::npos) << why;
  }
  // Under the limit, but not the camera's size: refused before decoding too.
  DecodeLimits limits;
  limits.expected_size = std::make_pair(640u, 480u);
  const std::string why = message([&] { decodeImage(lyingPng(4096, 4096), "d", limits); });
  EXPECT_NE(why.find("camera_info says 640x480"), std::string::npos) << why;
  EXPECT_NE(message([&] { decodeImage(lyingPng(0, 480), "d"); }).find("empty"), std::string::npos);
}

TEST(ImageCodec, TruncatedAndForeignBytesAreRefused) {
  const RgbdFrame frame = test::shippedFrame(100);
  std::vector<uint8_t> jpeg = encode(".jpg", frame.color), png = encode(".png", frame.depth);
  jpeg.resize(jpeg.size() / 2);
  png.resize(png.size() - 20);
  EXPECT_NE(message([&] { decodeImage(jpeg, "c"); }).find("JPEG is truncated"), std::string::npos);
  EXPECT_NE(message([&] { decodeImage(png, "d"); }).find("PNG is truncated"), std::string::npos);
  jpeg.resize(40);  // cut inside its headers: no size at all
  EXPECT_NE(message([&] { decodeImage(jpeg, "c"); }).find("before its start-of-frame"), std::string::npos);
  const std::vector<uint8_t> bmp = encode(".bmp", frame.color);
  EXPECT_NE(message([&] { decodeImage(bmp, "c"); }).find("neither PNG nor JPEG"), std::string::npos);
  EXPECT_NE(message([&] { decodeImage(std::vector<uint8_t>{}, "c"); }).find("empty"), std::string::npos);
}
