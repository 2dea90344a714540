// SPDX-License-Identifier: BSD-3-Clause
// The radar PCD reader (libparmg/src/io/radar_pcd*.cpp): the input is the whole file, header and
// body (ascii, binary with the nuScenes record or another, binary_compressed).
#include "parmg/io/radar_pcd.hpp"
#include "fuzz_target.hpp"

PARMG_FUZZ_TARGET(radar_pcd) {
  static const std::filesystem::path file = parmg::fuzz::ScratchDir("radar_pcd") / "sweep.pcd";
  const std::string_view bytes = input.Rest();
  parmg::fuzz::WriteFile(file, bytes);
  input.ErrorsStartWith(file.string() + ": ");
  // The file name parser sees the first bytes too (it never throws).
  (void)parmg::ParseNuScenesFileName(bytes.substr(0, 256));
  const parmg::PcdHeader header = parmg::ReadPcdHeader(file);
  const parmg::RadarPcd pcd = parmg::ReadRadarPcd(file);
  using parmg::fuzz::Require;
  Require(pcd.header.points == header.points && pcd.header.header_bytes == header.header_bytes,
          "ReadPcdHeader and ReadRadarPcd agree on the header");
  Require(pcd.detections.size() == (pcd.empty_by_nan_marker ? 0 : pcd.header.points),
          "one detection per declared point, none for the empty marker");
  Require((pcd.header.points == 0) == (pcd.decoder == parmg::PcdBodyDecoder::kNone),
          "a decoder ran exactly when there were points");
}
