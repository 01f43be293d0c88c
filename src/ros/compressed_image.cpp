#include "cmhanet_ros/compressed_image.hpp"

#include <cv_bridge/cv_bridge.h>

#include <cmath>
#include <cstring>
#include <opencv2/imgcodecs.hpp>

#include "cmhanet/core/errors.hpp"
#include "cmhanet/io/image_codec.hpp"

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

sensor_msgs::ImagePtr decodeCompressedColour(const sensor_msgs::CompressedImage& msg, const std::string& topic,
                                             const cmhanet::DecodeLimits& limits) {
  const std::string field = topic + ".data";
  const cmhanet::ImageHeader h = cmhanet::readImageHeader(msg.data.data(), msg.data.size(), field);
  if (h.bit_depth > 8 || h.channels == 2)
    throw cmhanet::InputError(field, "holds a " + std::to_string(h.bit_depth) + "-bit image of " +
                                         std::to_string(h.channels) +
                                         " channels; expected 8-bit grey, colour or colour + alpha (format '" +
                                         msg.format + "'; is it the colour image?)");
  const cv::Mat image = cmhanet::decodeImage(msg.data, field, limits, cv::IMREAD_UNCHANGED);
  if (image.type() == CV_8UC1) return toMessage(msg.header, "mono8", image);
  if (image.type() == CV_8UC3) return toMessage(msg.header, "bgr8", image);
  if (image.type() == CV_8UC4) return toMessage(msg.header, "bgra8", image);
  throw cmhanet::InputError(topic + ".data", "decodes to an image of OpenCV type " + std::to_string(image.type()) +
                                                 "; expected 8-bit grey, BGR or BGRA (format '" + msg.format + "')");
}

sensor_msgs::ImagePtr decodeCompressedDepth(const sensor_msgs::CompressedImage& msg, const std::string& topic,
                                            const cmhanet::DecodeLimits& limits) {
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
  if (metres && !(std::isfinite(header.quant_a) && std::isfinite(header.quant_b) && header.quant_a != 0.f))
    throw cmhanet::InputError(topic + ".data", "32FC1 quantisation (a " + std::to_string(header.quant_a) + ", b " +
                                                   std::to_string(header.quant_b) +
                                                   ") must be finite with a != 0: the header is corrupt");
  const std::string field = topic + ".data";
  const uint8_t* png = msg.data.data() + sizeof(header);
  const size_t png_size = msg.data.size() - sizeof(header);
  const cmhanet::ImageHeader h = cmhanet::readImageHeader(png, png_size, field);
  if (h.format != cmhanet::ImageHeader::Format::Png || h.bit_depth != 16 || h.channels != 1)
    throw cmhanet::InputError(field,
                              "does not hold a 16-bit grey PNG after the 12-byte header (format '" + format + "')");
  const cv::Mat decoded = cmhanet::decodeImage(png, png_size, field, limits, cv::IMREAD_UNCHANGED);
  if (decoded.type() != CV_16UC1)
    throw cmhanet::InputError(field, "does not hold a 16-bit PNG after the header (format '" + format + "')");
  if (!metres) return toMessage(msg.header, "16UC1", decoded);
  cv::Mat depth(decoded.size(), CV_32FC1, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  for (int v = 0; v < decoded.rows; ++v)
    for (int u = 0; u < decoded.cols; ++u) {
      const uint16_t q = decoded.at<uint16_t>(v, u);
      const float z = q == 0 ? 0.f : header.quant_a / (static_cast<float>(q) - header.quant_b);
      if (std::isfinite(z) && z > 0.f) depth.at<float>(v, u) = z;
    }
  return toMessage(msg.header, "32FC1", depth);
}

}  // namespace cmhanet_ros
