#include "cmhanet/io/image_codec.hpp"

#include <cstring>
#include <limits>
#include <opencv2/imgcodecs.hpp>

#include "cmhanet/core/errors.hpp"

namespace cmhanet {

namespace {

uint32_t bigEndian32(const uint8_t* p) {
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | uint32_t{p[3]};
}
uint32_t bigEndian16(const uint8_t* p) { return (uint32_t{p[0]} << 8) | uint32_t{p[1]}; }

bool isPng(const uint8_t* data, size_t size) {
  static const uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  return size >= 8 && std::memcmp(data, kSignature, 8) == 0;
}
bool isJpeg(const uint8_t* data, size_t size) { return size >= 3 && data[0] == 0xFF && data[1] == 0xD8; }

ImageHeader pngHeader(const uint8_t* data, size_t size, const std::string& field) {
  // Signature (8), then the IHDR chunk: length (4), "IHDR", width, height, bit depth, colour type.
  if (size < 8 + 8 + 10 || std::memcmp(data + 12, "IHDR", 4) != 0)
    throw InputError(field, "PNG has no IHDR chunk after its signature (cut short or not a PNG)");
  ImageHeader h{ImageHeader::Format::Png};
  h.width = bigEndian32(data + 16);
  h.height = bigEndian32(data + 20);
  h.bit_depth = data[24];
  switch (data[25]) {
    case 0:
      h.channels = 1;
      break;
    case 2:
      h.channels = 3;
      break;
    case 3:
      h.channels = 3;
      break;  // palette, decoded to colour
    case 4:
      h.channels = 2;
      break;
    case 6:
      h.channels = 4;
      break;
    default:
      throw InputError(field, "PNG colour type " + std::to_string(data[25]) + " is not a PNG colour type");
  }
  return h;
}

// A start-of-frame marker: baseline, extended, progressive, lossless, with
// Huffman or arithmetic coding (not DHT 0xC4, JPG 0xC8 or DAC 0xCC).
bool isStartOfFrame(uint8_t marker) {
  return marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
}

ImageHeader jpegHeader(const uint8_t* data, size_t size, const std::string& field) {
  size_t at = 2;  // after the start-of-image marker
  while (at + 4 <= size) {
    if (data[at] != 0xFF) throw InputError(field, "JPEG has bytes between its markers at offset " + std::to_string(at));
    const uint8_t marker = data[at + 1];
    if (marker == 0xFF) {  // fill byte
      ++at;
      continue;
    }
    if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD8)) {  // markers without a length
      at += 2;
      continue;
    }
    if (marker == 0xD9 || marker == 0xDA)
      throw InputError(field, "JPEG reaches its image data before a start-of-frame marker (no size)");
    const size_t length = bigEndian16(data + at + 2);
    if (length < 2) throw InputError(field, "JPEG marker segment of length " + std::to_string(length));
    if (isStartOfFrame(marker)) {
      if (at + 2 + 8 > size || length < 8) break;
      ImageHeader h{ImageHeader::Format::Jpeg};
      h.bit_depth = data[at + 4];
      h.height = bigEndian16(data + at + 5);
      h.width = bigEndian16(data + at + 7);
      h.channels = data[at + 9];
      return h;
    }
    at += 2 + length;
  }
  throw InputError(field, "JPEG ends before its start-of-frame marker (cut short)");
}

std::string size(uint64_t width, uint64_t height) { return std::to_string(width) + "x" + std::to_string(height); }

}  // namespace

ImageHeader readImageHeader(const uint8_t* data, size_t size, const std::string& field) {
  if (size == 0) throw InputError(field, "is empty");
  ImageHeader h;
  if (isPng(data, size))
    h = pngHeader(data, size, field);
  else if (isJpeg(data, size))
    h = jpegHeader(data, size, field);
  else
    throw InputError(field, "is neither PNG nor JPEG (its first bytes are no PNG or JPEG signature)");
  if (h.width == 0 || h.height == 0)
    throw InputError(field, "header says " + cmhanet::size(h.width, h.height) + " pixels: an empty image");
  return h;
}

void checkImageComplete(const uint8_t* data, size_t size, const std::string& field) {
  if (isJpeg(data, size)) {
    size_t end = size;
    while (end > 2 && data[end - 1] == 0x00) --end;  // some writers pad with zeros
    if (!(end >= 4 && data[end - 2] == 0xFF && data[end - 1] == 0xD9))
      throw InputError(field, "JPEG is truncated (no end-of-image marker)");
  } else if (isPng(data, size)) {
    if (!(size >= 12 && std::memcmp(data + size - 8, "IEND", 4) == 0))
      throw InputError(field, "PNG is truncated (no IEND chunk)");
  }
}

cv::Mat decodeImage(const uint8_t* data, size_t size, const std::string& field, const DecodeLimits& limits, int flags) {
  const ImageHeader h = readImageHeader(data, size, field);
  const uint64_t pixels = uint64_t{h.width} * h.height;
  if (pixels > limits.max_pixels)
    throw InputError(field, "header says " + cmhanet::size(h.width, h.height) + " pixels, more than the limit of " +
                                std::to_string(limits.max_pixels) + " (max_image_pixels)");
  if (limits.expected_size && (h.width != limits.expected_size->first || h.height != limits.expected_size->second))
    throw InputError(field, "header says " + cmhanet::size(h.width, h.height) + " pixels but its camera_info says " +
                                cmhanet::size(limits.expected_size->first, limits.expected_size->second));
  checkImageComplete(data, size, field);
  if (size > static_cast<size_t>(std::numeric_limits<int>::max()))
    throw InputError(field, "holds " + std::to_string(size) + " bytes: more than any camera image");
  cv::Mat image;
  try {
    // imdecode takes a non-const Mat header; it does not write to the bytes.
    image = cv::imdecode(cv::Mat(1, static_cast<int>(size), CV_8UC1, const_cast<uint8_t*>(data)), flags);
  } catch (const cv::Exception& e) {
    throw InputError(field, std::string("cannot be decoded: ") + e.what());
  }
  if (image.empty()) throw InputError(field, "cannot be decoded (corrupt PNG or JPEG data)");
  if (static_cast<uint32_t>(image.cols) != h.width || static_cast<uint32_t>(image.rows) != h.height)
    throw InputError(field, "decodes to " + cmhanet::size(image.cols, image.rows) + " pixels, not the " +
                                cmhanet::size(h.width, h.height) + " its header says");
  return image;
}

}  // namespace cmhanet
