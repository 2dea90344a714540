// SPDX-License-Identifier: BSD-3-Clause
// ReadLidarPcdBin (`libparmg/src/io/lidar_pcd_bin.cpp`): the whole `.pcd.bin` file.
#include <cmath>
#include <cstring>

#include "fuzz_target.hpp"
#include "parmg/io/lidar_pcd_bin.hpp"

PARMG_FUZZ_TARGET(lidar_pcd_bin) {
  static const std::filesystem::path file = parmg::fuzz::ScratchDir("lidar_pcd_bin") / "sweep.pcd.bin";
  parmg::fuzz::WriteFile(file, input.Rest());
  input.ErrorsStartWith(file.string() + ": ");
  const auto points = parmg::ReadLidarPcdBin(file);
  parmg::fuzz::Require(points.size() * 20 == input.Rest().size(), "one point per 20-byte record");
  parmg::fuzz::Require(points.empty() || std::memcmp(points.data(), input.Rest().data(), input.Rest().size()) == 0,
                       "the records as they are in the file");
  for (const parmg::LidarPoint& p : points) {
    parmg::fuzz::Require(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) && std::isfinite(p.intensity) &&
                             std::isfinite(p.ring),
                         "every field finite");
  }
}
