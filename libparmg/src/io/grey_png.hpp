// SPDX-License-Identifier: BSD-3-Clause
// Private to parmg_io: a reader of the one PNG kind spinning radars ship (8-bit greyscale, not
// interlaced) on libdeflate, 2.3x faster than OpenCV's libpng on an Oxford scan (docs/architecture.md).
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

#include <opencv2/core/mat.hpp>

namespace parmg::io_detail {

/// The image of 'bytes' (a whole PNG file) if it is 8-bit greyscale and not interlaced; an empty
/// Mat for any other kind (the caller's general decoder reads those). InputError naming 'file' for
/// a damaged file: a chunk that runs past the end or fails its CRC, no IHDR first, no IDAT or
/// IEND, image data that does not inflate to exactly height · (width + 1) bytes, a filter type
/// above 4.
cv::Mat DecodeGreyPng(const std::vector<std::uint8_t>& bytes, const std::filesystem::path& file);

}  // namespace parmg::io_detail
