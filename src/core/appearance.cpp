#include "cmhanet/features/appearance.hpp"

#include <opencv2/imgproc.hpp>

namespace cmhanet {

namespace {
constexpr int kWidth = 40, kHeight = 30;
}

AppearanceDescriptor describeAppearance(const RgbdFrame& frame) {
  cv::Mat grey;
  if (!frame.color.empty()) {
    cv::cvtColor(frame.color, grey, cv::COLOR_RGB2GRAY);
    grey.convertTo(grey, CV_32F);
  } else if (!frame.depth.empty()) {
    frame.depth.convertTo(grey, CV_32F, frame.depth.type() == CV_16UC1 ? 0.001 : 1.0);
    cv::patchNaNs(grey, 0.0);
  } else {
    return {};
  }
  cv::Mat small;
  cv::resize(grey, small, cv::Size(kWidth, kHeight), 0, 0, cv::INTER_AREA);
  cv::GaussianBlur(small, small, cv::Size(0, 0), 1.0);
  AppearanceDescriptor d(kWidth * kHeight);
  for (int r = 0; r < kHeight; ++r)
    for (int c = 0; c < kWidth; ++c) d[r * kWidth + c] = small.at<float>(r, c);
  d.array() -= d.mean();
  const float norm = d.norm();
  if (!(norm > 1e-6f)) return {};
  return d / norm;
}

double appearanceSimilarity(const AppearanceDescriptor& a, const AppearanceDescriptor& b) {
  if (a.size() == 0 || a.size() != b.size()) return -1.0;
  return a.dot(b);
}

}  // namespace cmhanet
