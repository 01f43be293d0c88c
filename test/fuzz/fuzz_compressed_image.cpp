// libFuzzer target: CompressedImage messages of the compressed and
// compressedDepth transports -> the node's decoders. The input's first byte
// picks the transport and format, the rest is the message's data. Bad input may
// only ever surface as cmhanet::InputError; anything else (an OpenCV exception,
// a crash, a sanitizer report, a huge allocation) is a finding.
#include <cstring>

#include "cmhanet/core/errors.hpp"
#include "cmhanet_ros/compressed_image.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  static const char* const kFormats[] = {"rgb8; jpeg compressed bgr8", "16UC1; compressedDepth png",
                                         "32FC1; compressedDepth png", "mono16; compressedDepth png",
                                         "16UC1; compressedDepth rvl", "nonsense"};
  const uint8_t pick = data[0];
  sensor_msgs::CompressedImage msg;
  msg.format = kFormats[(pick >> 1) % (sizeof(kFormats) / sizeof(kFormats[0]))];
  msg.data.assign(data + 1, data + size);
  cmhanet::DecodeLimits limits;
  limits.max_pixels = 1 << 20;  // a megapixel keeps each run fast; the check is the same
  if (pick & 0x80) limits.expected_size = std::make_pair(64u, 48u);
  try {
    if (pick & 1)
      cmhanet_ros::decodeCompressedDepth(msg, "depth/image/compressedDepth", limits);
    else
      cmhanet_ros::decodeCompressedColour(msg, "rgb/image/compressed", limits);
  } catch (const cmhanet::InputError&) {
  }
  return 0;
}
