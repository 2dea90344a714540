// SPDX-License-Identifier: BSD-3-Clause
// 8-bit greyscale PNGs (grey_png.hpp): the chunks (PNG spec 5), the zlib stream by libdeflate, then
// each row's filter undone (PNG spec 9, one byte a pixel).
#include "grey_png.hpp"

#include <cstring>
#include <string>

#include <libdeflate.h>

#include "parmg/core/error.hpp"

namespace parmg::io_detail {
namespace {

std::uint32_t BigEndian32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | std::uint32_t{p[3]};
}

int Paeth(int a, int b, int c) {
  const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  return pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
}

// Row 'dst' from its filtered bytes 'src' and the row above 'up' (zeros for the first). The pixel
// to the left is carried in a local: through the pointers (which may alias) it was reloaded each
// byte, 3 ns a pixel on an Oxford scan.
bool Unfilter(std::uint8_t type, const std::uint8_t* src, const std::uint8_t* up, std::uint8_t* dst, std::size_t w) {
  std::uint8_t left = 0, up_left = 0;
  switch (type) {
    case 0:
      std::memcpy(dst, src, w);
      return true;
    case 1:
      for (std::size_t x = 0; x < w; ++x) dst[x] = left = static_cast<std::uint8_t>(src[x] + left);
      return true;
    case 2:
      for (std::size_t x = 0; x < w; ++x) dst[x] = static_cast<std::uint8_t>(src[x] + up[x]);
      return true;
    case 3:
      for (std::size_t x = 0; x < w; ++x) dst[x] = left = static_cast<std::uint8_t>(src[x] + ((left + up[x]) >> 1));
      return true;
    case 4:
      for (std::size_t x = 0; x < w; ++x) {
        const std::uint8_t above = up[x];
        dst[x] = left = static_cast<std::uint8_t>(src[x] + Paeth(left, above, up_left));
        up_left = above;
      }
      return true;
    default:
      return false;
  }
}

struct Decompressor {
  libdeflate_decompressor* d = libdeflate_alloc_decompressor();
  ~Decompressor() { libdeflate_free_decompressor(d); }
};

}  // namespace

cv::Mat DecodeGreyPng(const std::vector<std::uint8_t>& bytes, const std::filesystem::path& file) {
  static const std::uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  auto damaged = [&](const std::string& what) {
    return InputError(file.string() + ": not a readable PNG (" + what + ")");
  };
  if (bytes.size() < 8 || std::memcmp(bytes.data(), kSignature, 8) != 0) throw damaged("no PNG signature");
  // 1. The chunks, each checked against its CRC: IHDR first, the IDATs' data joined, up to IEND.
  std::size_t at = 8;
  std::uint32_t width = 0, height = 0;
  std::vector<std::uint8_t> zdata;
  bool header = false, end = false;
  while (!end) {
    if (bytes.size() - at < 12) throw damaged("a chunk runs past the end of the file");
    const std::uint32_t length = BigEndian32(&bytes[at]);
    if (length > bytes.size() - at - 12) throw damaged("a chunk runs past the end of the file");
    const std::uint8_t* type = &bytes[at + 4];
    const std::uint8_t* data = type + 4;
    if (libdeflate_crc32(0, type, length + 4) != BigEndian32(data + length)) throw damaged("a chunk fails its CRC");
    if (!header) {
      if (std::memcmp(type, "IHDR", 4) != 0 || length != 13) throw damaged("no IHDR first");
      width = BigEndian32(data), height = BigEndian32(data + 4);
      // Anything but 8-bit greyscale, standard compression and filtering, not interlaced: not ours.
      if (data[8] != 8 || data[9] != 0 || data[10] != 0 || data[11] != 0 || data[12] != 0) return {};
      if (width == 0 || height == 0 || width > (1U << 24) || height > (1U << 24)) throw damaged("bad size");
      header = true;
    } else if (std::memcmp(type, "IDAT", 4) == 0) {
      zdata.insert(zdata.end(), data, data + length);
    } else if (std::memcmp(type, "IEND", 4) == 0) {
      end = true;
    }
    at += 12 + length;
  }
  if (zdata.empty()) throw damaged("no image data");
  // 2. The image data inflate to one filter byte and 'width' pixels a row.
  const std::size_t stride = std::size_t{width} + 1, expected = stride * height;
  std::vector<std::uint8_t> raw(expected);
  static thread_local Decompressor inflater;
  std::size_t got = 0;
  if (inflater.d == nullptr) throw std::bad_alloc();
  if (libdeflate_zlib_decompress(inflater.d, zdata.data(), zdata.size(), raw.data(), raw.size(), &got) !=
          LIBDEFLATE_SUCCESS ||
      got != expected) {
    throw damaged("the image data do not inflate to " + std::to_string(height) + " rows of " + std::to_string(width) +
                  " pixels");
  }
  // 3. Each row's filter undone against the row above.
  cv::Mat img(static_cast<int>(height), static_cast<int>(width), CV_8UC1);
  const std::vector<std::uint8_t> zeros(width, 0);
  for (std::uint32_t r = 0; r < height; ++r) {
    const std::uint8_t* up = r == 0 ? zeros.data() : img.ptr<std::uint8_t>(static_cast<int>(r) - 1);
    if (!Unfilter(raw[r * stride], &raw[r * stride + 1], up, img.ptr<std::uint8_t>(static_cast<int>(r)), width))
      throw damaged("row " + std::to_string(r) + " has filter type " + std::to_string(raw[r * stride]));
  }
  return img;
}

}  // namespace parmg::io_detail
