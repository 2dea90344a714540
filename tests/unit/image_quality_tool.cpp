// SPDX-License-Identifier: BSD-3-Clause
// The image-quality functions on images from files, for tests/python/test_image_quality.py:
//   parmg_image_quality_tool ssim A B [gaussian|uniform] [data_range]   prints the mean SSIM
//   parmg_image_quality_tool piqe A      prints the score, then the active, artifact and noise blocks
// An image file is two little-endian int64 (rows, cols) then rows × cols little-endian float64,
// row-major. The values are printed with 17 significant digits; the milliseconds the call took go
// to stderr.
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <fstream>
#include <stdexcept>
#include <string>

#include "parmg/study/image_quality.hpp"

namespace {

parmg::study::GrayImage Read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open " + path);
  std::int64_t size[2] = {0, 0};
  in.read(reinterpret_cast<char*>(size), sizeof size);
  if (!in || size[0] <= 0 || size[1] <= 0 || size[0] > 100000 || size[1] > 100000) {
    throw std::runtime_error(path + ": bad header");
  }
  parmg::study::GrayImage image{static_cast<int>(size[0]), static_cast<int>(size[1]), {}};
  image.pixels.resize(static_cast<std::size_t>(size[0] * size[1]));
  in.read(reinterpret_cast<char*>(image.pixels.data()),
          static_cast<std::streamsize>(image.pixels.size() * sizeof(double)));
  if (!in) throw std::runtime_error(path + ": short file");
  return image;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string mode = argc > 1 ? argv[1] : "";
    using Clock = std::chrono::steady_clock;
    if (mode == "ssim" && argc >= 4) {
      const auto a = Read(argv[2]);
      const auto b = Read(argv[3]);
      parmg::study::SsimOptions options;
      if (argc > 4) {
        const std::string window = argv[4];
        if (window == "uniform") {
          options.window = parmg::study::SsimWindow::kUniform7;
        } else if (window != "gaussian") {
          throw std::runtime_error("unknown window " + window);
        }
      }
      if (argc > 5) options.data_range = std::stod(argv[5]);
      const auto start = Clock::now();
      const double value = parmg::study::Ssim(a, b, options);
      const std::chrono::duration<double, std::milli> ms = Clock::now() - start;
      std::printf("%.17g\n", value);
      std::fprintf(stderr, "%.3f\n", ms.count());
      return 0;
    }
    if (mode == "piqe" && argc == 3) {
      const auto a = Read(argv[2]);
      const auto start = Clock::now();
      const auto result = parmg::study::PiqeDetails(a);
      const std::chrono::duration<double, std::milli> ms = Clock::now() - start;
      std::printf("%.17g %d %d %d\n", result.score, result.active_blocks, result.artifact_blocks, result.noise_blocks);
      std::fprintf(stderr, "%.3f\n", ms.count());
      return 0;
    }
    std::fprintf(stderr, "usage: %s ssim A B [gaussian|uniform] [data_range] | piqe A\n", argv[0]);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "parmg_image_quality_tool: %s\n", e.what());
    return 1;
  }
}
