#pragma once
// sensor_msgs/CompressedImage -> sensor_msgs/Image, for bags and drivers that
// publish image_transport's compressed topics (Debian ships no image_transport
// plugins, so the node decodes them itself with OpenCV). The header's size is
// checked against `limits` before anything is decoded. Failures throw
// cmhanet::InputError naming the topic and the format.
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>

#include <string>

#include "cmhanet/io/image_codec.hpp"

namespace cmhanet_ros {

/// The `compressed` transport: JPEG or PNG colour -> bgr8 (mono8 for a grey image).
sensor_msgs::ImagePtr decodeCompressedColour(const sensor_msgs::CompressedImage& msg, const std::string& topic,
                                             const cmhanet::DecodeLimits& limits = {});

/// The `compressedDepth` transport: format "16UC1; compressedDepth png" (millimetres)
/// or "32FC1; compressedDepth png" (metres, stored as quantised inverse depth),
/// each a 12-byte header (format, two quantisation parameters) before the PNG.
/// RVL ("compressedDepth rvl") is refused with a message.
sensor_msgs::ImagePtr decodeCompressedDepth(const sensor_msgs::CompressedImage& msg, const std::string& topic,
                                            const cmhanet::DecodeLimits& limits = {});

}  // namespace cmhanet_ros
