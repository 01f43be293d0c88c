#pragma once
// Bounded decoding of PNG and JPEG bytes (image files, compressed image
// messages). The size a file claims is read from its header before anything is
// allocated, so a few bytes that claim a huge image (a decompression bomb, a
// lying header) are refused with a message instead of costing gigabytes or
// making OpenCV throw. A file cut short is refused too: libjpeg and libpng only
// warn and fill in the missing part, which would register as if it were real.
// Every failure is a cmhanet::InputError naming `field`.
#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

namespace cmhanet {

/// What a PNG or JPEG header says of the image it holds.
struct ImageHeader {
  enum class Format { Png, Jpeg } format;
  uint32_t width = 0, height = 0;
  int channels = 0;   ///< 1 grey, 2 grey + alpha, 3 colour, 4 colour + alpha (PNG palette: 3)
  int bit_depth = 0;  ///< bits per channel as stored (PNG 1-16, JPEG 8 or 12)
};

/// A camera-sized limit: 8 K x 4 K pixels (a 16-bit image of it is 64 MB).
constexpr uint64_t kDefaultMaxImagePixels = 8192ull * 4096ull;

struct DecodeLimits {
  uint64_t max_pixels = kDefaultMaxImagePixels;
  /// The size the image must have (its camera_info's), when known.
  std::optional<std::pair<uint32_t, uint32_t>> expected_size;
};

/// Parses the PNG IHDR chunk or the JPEG start-of-frame marker; throws when the
/// bytes are neither, or the header is cut short or says 0 pixels.
ImageHeader readImageHeader(const uint8_t* data, size_t size, const std::string& field);

/// Throws when the bytes end before the PNG's IEND chunk or the JPEG's
/// end-of-image marker.
void checkImageComplete(const uint8_t* data, size_t size, const std::string& field);

/// readImageHeader, the limits, checkImageComplete, then cv::imdecode with
/// `flags`; OpenCV's own exceptions come back as InputError too.
cv::Mat decodeImage(const uint8_t* data, size_t size, const std::string& field, const DecodeLimits& limits = {},
                    int flags = -1 /* cv::IMREAD_UNCHANGED */);

inline cv::Mat decodeImage(const std::vector<uint8_t>& bytes, const std::string& field, const DecodeLimits& limits = {},
                           int flags = -1) {
  return decodeImage(bytes.data(), bytes.size(), field, limits, flags);
}

}  // namespace cmhanet
