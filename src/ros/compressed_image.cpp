#include "cmhanet_ros/compressed_image.hpp"

#include <cv_bridge/cv_bridge.h>

#include <cstring>
#include <opencv2/imgcodecs.hpp>

#include "cmhanet/errors.hpp"

namespace cmhanet_ros {

namespace {

// compressed_depth_image_transport's ConfigHeader: the format enum, then the
// inverse-depth quantisation (depth = a / (q - b)) used for 32FC1.
struct DepthHeader {
  int32_t format;
  float quant_a, quant_b;
};
static_assert(sizeof(DepthHeader) == 12, "compressedDepth's header is 12 bytes");

sensor_msgs::ImagePtr toMessage(const std_msgs::Header& header, const std::string& encoding, const cv::Mat& image) {
  return cv_bridge::CvImage(header, encoding, image).toImageMsg();
}

}  // namespace

sensor_msgs::ImagePtr decodeCompressedColour(const sensor_msgs::CompressedImage& msg, const std::string& topic) {
  if (msg.data.empty()) throw cmhanet::InputError(topic + ".data", "is empty");
  const cv::Mat image = cv::imdecode(msg.data, cv::IMREAD_UNCHANGED);
  if (image.empty())
    throw cmhanet::InputError(
        topic + ".data", "cannot be decoded as JPEG or PNG (format '" + msg.format + "'); is it the colour image?");
  if (image.type() == CV_8UC1) return toMessage(msg.header, "mono8", image);
  if (image.type() == CV_8UC3) return toMessage(msg.header, "bgr8", image);
  if (image.type() == CV_8UC4) return toMessage(msg.header, "bgra8", image);
  throw cmhanet::InputError(topic + ".data", "decodes to an image of OpenCV type " + std::to_string(image.type()) +
                                                 "; expected 8-bit grey, BGR or BGRA (format '" + msg.format + "')");
}

sensor_msgs::ImagePtr decodeCompressedDepth(const sensor_msgs::CompressedImage& msg, const std::string& topic) {
  const std::string& format = msg.format;
  if (format.find("rvl") != std::string::npos)
    throw cmhanet::InputError(topic + ".format", "'" + format + "': RVL is not supported; record with png");
  const bool metres = format.find("32FC1") != std::string::npos;
  if (!metres && format.find("16UC1") == std::string::npos && format.find("mono16") == std::string::npos)
    throw cmhanet::InputError(topic + ".format", "'" + format + "': expected 16UC1 or 32FC1 compressedDepth");
  if (msg.data.size() <= sizeof(DepthHeader))
    throw cmhanet::InputError(topic + ".data", "holds " + std::to_string(msg.data.size()) +
                                                   " bytes: too short for the 12-byte header and a PNG");
  DepthHeader header;
  std::memcpy(&header, msg.data.data(), sizeof(header));
  const std::vector<uint8_t> png(msg.data.begin() + sizeof(header), msg.data.end());
  const cv::Mat decoded = cv::imdecode(png, cv::IMREAD_UNCHANGED);
  if (decoded.empty() || decoded.type() != CV_16UC1)
    throw cmhanet::InputError(topic + ".data", "does not hold a 16-bit PNG after the header (format '" + format + "')");
  if (!metres) return toMessage(msg.header, "16UC1", decoded);
  cv::Mat depth(decoded.size(), CV_32FC1, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  for (int v = 0; v < decoded.rows; ++v)
    for (int u = 0; u < decoded.cols; ++u) {
      const uint16_t q = decoded.at<uint16_t>(v, u);
      if (q != 0) depth.at<float>(v, u) = header.quant_a / (static_cast<float>(q) - header.quant_b);
    }
  return toMessage(msg.header, "32FC1", depth);
}

}  // namespace cmhanet_ros
