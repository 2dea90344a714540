// SPDX-License-Identifier: BSD-3-Clause
// The 8-bit greyscale PNG reader: the same pixels as OpenCV's libpng on the real Oxford scans and
// on PNGs built here with each of the five filter types, and damaged files named.
#include "grey_png.hpp"

#include <fstream>
#include <iterator>
#include <random>
#include <string>

#include <gtest/gtest.h>
#include <libdeflate.h>
#include <opencv2/imgcodecs.hpp>

#include "parmg/core/error.hpp"

namespace parmg::io_detail {
namespace {

namespace fs = std::filesystem;

std::vector<std::uint8_t> Bytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

bool Same(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::countNonZero(a != b) == 0;
}

void Put32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) out.push_back(static_cast<std::uint8_t>(v >> s));
}

void Chunk(std::vector<std::uint8_t>& png, const char* type, const std::vector<std::uint8_t>& data) {
  Put32(png, static_cast<std::uint32_t>(data.size()));
  std::vector<std::uint8_t> body(type, type + 4);
  body.insert(body.end(), data.begin(), data.end());
  png.insert(png.end(), body.begin(), body.end());
  Put32(png, libdeflate_crc32(0, body.data(), body.size()));
}

// A PNG of 'img' whose row r is filtered with filter type r % 5, as the PNG spec (section 9) defines them.
std::vector<std::uint8_t> PngWithEveryFilter(const cv::Mat& img) {
  const int w = img.cols;
  std::vector<std::uint8_t> raw;
  for (int r = 0; r < img.rows; ++r) {
    const std::uint8_t type = static_cast<std::uint8_t>(r % 5);
    raw.push_back(type);
    for (int x = 0; x < w; ++x) {
      const int a = x > 0 ? img.at<std::uint8_t>(r, x - 1) : 0, b = r > 0 ? img.at<std::uint8_t>(r - 1, x) : 0;
      const int c = x > 0 && r > 0 ? img.at<std::uint8_t>(r - 1, x - 1) : 0;
      const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
      const int paeth = pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      const int predictor[5] = {0, a, b, (a + b) / 2, paeth};
      raw.push_back(static_cast<std::uint8_t>(img.at<std::uint8_t>(r, x) - predictor[type]));
    }
  }
  libdeflate_compressor* c = libdeflate_alloc_compressor(6);
  std::vector<std::uint8_t> z(libdeflate_zlib_compress_bound(c, raw.size()));
  z.resize(libdeflate_zlib_compress(c, raw.data(), raw.size(), z.data(), z.size()));
  libdeflate_free_compressor(c);
  static const std::uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  std::vector<std::uint8_t> png(kSignature, kSignature + 8);
  std::vector<std::uint8_t> ihdr;
  Put32(ihdr, static_cast<std::uint32_t>(w));
  Put32(ihdr, static_cast<std::uint32_t>(img.rows));
  for (const std::uint8_t b : {8, 0, 0, 0, 0}) ihdr.push_back(b);
  Chunk(png, "IHDR", ihdr);
  // The image data in two IDAT chunks, as encoders split them.
  Chunk(png, "IDAT", std::vector<std::uint8_t>(z.begin(), z.begin() + static_cast<std::ptrdiff_t>(z.size() / 2)));
  Chunk(png, "IDAT", std::vector<std::uint8_t>(z.begin() + static_cast<std::ptrdiff_t>(z.size() / 2), z.end()));
  Chunk(png, "IEND", {});
  return png;
}

TEST(GreyPng, TheRealScansDecodeAsOpenCvDecodesThem) {
  const fs::path dir = fs::path(PARMG_FIXTURES_DIR) / "oxford_polar_mini" / "radar";
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::vector<std::uint8_t> bytes = Bytes(e.path());
    const cv::Mat ours = DecodeGreyPng(bytes, e.path()), theirs = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
    ASSERT_EQ(ours.rows, 400) << e.path();
    ASSERT_EQ(ours.cols, 3779);
    EXPECT_TRUE(Same(ours, theirs)) << e.path();
    ++n;
  }
  EXPECT_EQ(n, 3);
}

TEST(GreyPng, EveryFilterTypeUndoneAsTheSpecDefinesIt) {
  cv::Mat img(23, 37, CV_8UC1);
  std::mt19937 random(7);
  for (int r = 0; r < img.rows; ++r)
    for (int x = 0; x < img.cols; ++x) img.at<std::uint8_t>(r, x) = static_cast<std::uint8_t>(random() % 256);
  const std::vector<std::uint8_t> png = PngWithEveryFilter(img);
  EXPECT_TRUE(Same(DecodeGreyPng(png, "t.png"), img));
  EXPECT_TRUE(Same(cv::imdecode(png, cv::IMREAD_UNCHANGED), img));  // the file is a valid PNG
  // OpenCV's own encoder (libpng's adaptive filters) read back alike.
  std::vector<std::uint8_t> encoded;
  ASSERT_TRUE(cv::imencode(".png", img, encoded));
  EXPECT_TRUE(Same(DecodeGreyPng(encoded, "t.png"), img));
}

TEST(GreyPng, OtherKindsAreLeftToTheGeneralDecoderAndDamageIsNamed) {
  const cv::Mat colour(4, 5, CV_8UC3, cv::Scalar(1, 2, 3));
  std::vector<std::uint8_t> encoded;
  ASSERT_TRUE(cv::imencode(".png", colour, encoded));
  EXPECT_TRUE(DecodeGreyPng(encoded, "c.png").empty());
  const cv::Mat img(6, 9, CV_8UC1, cv::Scalar(42));
  const std::vector<std::uint8_t> good = PngWithEveryFilter(img);
  auto error = [](const std::vector<std::uint8_t>& bytes) {
    try {
      DecodeGreyPng(bytes, "d.png");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  std::vector<std::uint8_t> bad = good;
  bad[40] ^= 0xFF;  // inside the first IDAT: its CRC no longer holds
  EXPECT_EQ(error(bad), "d.png: not a readable PNG (a chunk fails its CRC)");
  bad = std::vector<std::uint8_t>(good.begin(), good.begin() + 30);
  EXPECT_EQ(error(bad), "d.png: not a readable PNG (a chunk runs past the end of the file)");
  bad = good;
  bad[0] = 0;
  EXPECT_EQ(error(bad), "d.png: not a readable PNG (no PNG signature)");
  // A height of 7 where the data hold 6 rows (the CRC made right again).
  cv::Mat taller(7, 9, CV_8UC1, cv::Scalar(42));
  std::vector<std::uint8_t> seven = PngWithEveryFilter(taller), six = good;
  // Splice the six-row image data under the seven-row header: the IHDR of 'seven', the rest of 'six'.
  std::vector<std::uint8_t> spliced;
  for (std::size_t i = 0; i < six.size(); ++i) spliced.push_back(i < 33 ? seven[i] : six[i]);
  EXPECT_EQ(error(spliced), "d.png: not a readable PNG (the image data do not inflate to 7 rows of 9 pixels)");
}

}  // namespace
}  // namespace parmg::io_detail
