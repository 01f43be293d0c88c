#include "cmhanet/io/compressed_frame.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cmhanet/core/errors.hpp"
#include "cmhanet/io/image_codec.hpp"

namespace cmhanet {

namespace {

/// The cameras and where the frame came from: the same fields both ways.
template <typename From, typename To>
void copyCameras(const From& from, To& to) {
  to.depth_intrinsics = from.depth_intrinsics;
  to.color_intrinsics = from.color_intrinsics;
  to.depth_registered_to_color = from.depth_registered_to_color;
  to.T_color_depth = from.T_color_depth;
  to.stamp = from.stamp;
  to.frame_id = from.frame_id;
}

}  // namespace

CompressedFrame CompressedFrame::compress(const RgbdFrame& frame, int jpeg_quality) {
  CompressedFrame out;
  cv::Mat millimetres;
  if (frame.depth.type() == CV_16UC1) {
    millimetres = frame.depth;
  } else if (frame.depth.type() == CV_32FC1) {
    cv::Mat metres = frame.depth.clone();
    cv::patchNaNs(metres, 0.0);
    metres.setTo(0.0f, (metres < 0.0f) | (metres > 65.535f));
    metres.convertTo(millimetres, CV_16UC1, 1000.0);
  } else {
    throw InputError("depth", "CV_16UC1 millimetres or CV_32FC1 metres expected");
  }
  // Level 1: a few milliseconds a frame, near the size of the best level for depth.
  if (!cv::imencode(".png", millimetres, out.depth_png, {cv::IMWRITE_PNG_COMPRESSION, 1}))
    throw InputError("depth", "cannot be encoded as PNG");
  if (!frame.color.empty()) {
    cv::Mat bgr;
    cv::cvtColor(frame.color, bgr, cv::COLOR_RGB2BGR);
    if (!cv::imencode(".jpg", bgr, out.color_jpeg, {cv::IMWRITE_JPEG_QUALITY, jpeg_quality}))
      throw InputError("color", "cannot be encoded as JPEG");
  }
  copyCameras(frame, out);
  return out;
}

RgbdFrame CompressedFrame::decompress(const std::string& field) const {
  RgbdFrame frame;
  DecodeLimits depth_limits;
  depth_limits.expected_size =
      std::make_pair(static_cast<uint32_t>(depth_intrinsics.width), static_cast<uint32_t>(depth_intrinsics.height));
  frame.depth = decodeImage(depth_png, field + ".depth", depth_limits, cv::IMREAD_UNCHANGED);
  if (frame.depth.type() != CV_16UC1) throw InputError(field + ".depth", "a 16-bit single-channel PNG expected");
  if (!color_jpeg.empty()) {
    const CameraIntrinsics& camera = depth_registered_to_color ? depth_intrinsics : color_intrinsics;
    DecodeLimits color_limits;
    color_limits.expected_size =
        std::make_pair(static_cast<uint32_t>(camera.width), static_cast<uint32_t>(camera.height));
    const cv::Mat bgr = decodeImage(color_jpeg, field + ".color", color_limits, cv::IMREAD_COLOR);
    cv::cvtColor(bgr, frame.color, cv::COLOR_BGR2RGB);
  }
  copyCameras(*this, frame);
  return frame;
}

}  // namespace cmhanet
