// libFuzzer target: Image / CameraInfo / PointCloud2 messages with fuzzed
// sizes, steps, encodings, fields, intrinsics and data -> the node's frame
// conversion. Bad input may only ever surface as cmhanet::InputError; anything
// else (a crash, a sanitizer report, another exception) is a finding.
#include <fuzzer/FuzzedDataProvider.h>

#include "cmhanet/core/errors.hpp"
#include "cmhanet_ros/frame_conversion.hpp"

namespace {

uint32_t someSize(FuzzedDataProvider& in, uint32_t small) {
  // Mostly camera-like sizes, sometimes anything (overflow hunting).
  return in.ConsumeBool() ? in.ConsumeIntegralInRange<uint32_t>(0, small) : in.ConsumeIntegral<uint32_t>();
}

std::vector<uint8_t> someData(FuzzedDataProvider& in) {
  const size_t size = in.ConsumeIntegralInRange<size_t>(0, 1 << 15);
  std::vector<uint8_t> data = in.ConsumeBytes<uint8_t>(size);
  data.resize(size, 0x7f);
  return data;
}

sensor_msgs::Image someImage(FuzzedDataProvider& in, uint32_t width, uint32_t height) {
  static const char* const kEncodings[] = {"rgb8",  "bgr8",  "rgba8", "bgra8",       "mono8",    "16UC1", "mono16",
                                           "32FC1", "rgb16", "8UC3",  "bayer_rggb8", "nonsense", ""};
  sensor_msgs::Image m;
  m.width = in.ConsumeBool() ? width : someSize(in, 96);
  m.height = in.ConsumeBool() ? height : someSize(in, 96);
  m.encoding = in.PickValueInArray(kEncodings);
  m.is_bigendian = in.ConsumeBool();
  m.step = in.ConsumeBool() ? m.width * in.ConsumeIntegralInRange<uint32_t>(1, 4) : someSize(in, 512);
  m.header.frame_id = in.ConsumeBool() ? "camera" : "";
  m.header.stamp.sec = in.ConsumeIntegral<uint32_t>();
  m.data = someData(in);
  return m;
}

sensor_msgs::CameraInfo someInfo(FuzzedDataProvider& in, uint32_t width, uint32_t height) {
  sensor_msgs::CameraInfo info;
  info.width = in.ConsumeBool() ? width : someSize(in, 64);
  info.height = in.ConsumeBool() ? height : someSize(in, 64);
  for (double& k : info.K)
    k = in.ConsumeBool() ? in.ConsumeFloatingPointInRange<double>(-100.0, 100.0) : in.ConsumeFloatingPoint<double>();
  return info;
}

sensor_msgs::PointCloud2 someCloud(FuzzedDataProvider& in, uint32_t width, uint32_t height) {
  sensor_msgs::PointCloud2 cloud;
  cloud.width = in.ConsumeBool() ? width : someSize(in, 64);
  cloud.height = in.ConsumeBool() ? height : someSize(in, 64);
  const int fields = in.ConsumeIntegralInRange<int>(0, 4);
  static const char* const kNames[] = {"x", "y", "z", "rgb"};
  for (int k = 0; k < fields; ++k) {
    sensor_msgs::PointField f;
    f.name = in.PickValueInArray(kNames);
    f.offset = in.ConsumeBool() ? 4 * k : in.ConsumeIntegral<uint32_t>();
    f.datatype = in.ConsumeIntegralInRange<uint8_t>(1, 8);
    f.count = 1;
    cloud.fields.push_back(f);
  }
  cloud.point_step = in.ConsumeBool() ? 16 : someSize(in, 64);
  cloud.row_step = in.ConsumeBool() ? cloud.point_step * cloud.width : someSize(in, 4096);
  cloud.is_bigendian = in.ConsumeBool() && in.ConsumeBool();
  cloud.data = someData(in);
  return cloud;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider in(data, size);
  // Around the smallest size converted (64 x 64) and a little above.
  const uint32_t width = in.ConsumeIntegralInRange<uint32_t>(0, 96);
  const uint32_t height = in.ConsumeIntegralInRange<uint32_t>(0, 96);
  const bool with_cloud = in.ConsumeBool();
  const sensor_msgs::Image rgb = someImage(in, width, height);
  const sensor_msgs::CameraInfo info = someInfo(in, width, height);
  try {
    if (with_cloud)
      cmhanet_ros::toRgbdFrame(rgb, info, someCloud(in, width, height));
    else
      cmhanet_ros::toRgbdFrame(rgb, info, someImage(in, width, height));
  } catch (const cmhanet::InputError&) {
  }
  return 0;
}
