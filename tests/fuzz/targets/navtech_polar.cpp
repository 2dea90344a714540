// SPDX-License-Identifier: BSD-3-Clause
// The spinning-radar readers (libparmg/src/io/navtech_polar.cpp): OpenNavtechFolder, every
// ReadNavtechSweep and ReadNavtechPoses. Two minimal valid folders, Oxford format (four azimuths
// of 20 bins a scan) and RADIATE (six range bins of 400 azimuths); byte 0 % 2 chooses the folder,
// (byte 0 / 2) % its file count the file the rest of the input replaces, and for Oxford bit 7 reads
// without a range step (so the format's own width is required).
#include <cmath>

#include "fuzz_target.hpp"
#include "parmg/io/navtech_polar.hpp"

namespace {

using parmg::fuzz::Skeleton;

// PNGs written by zlib (tests/fuzz/README.md): Oxford rows of stamp, counter (0, 1400, 2800,
// 4200), valid flag and 20 power bins; RADIATE six rows of 400 columns.
std::string OxfordPng(bool second) {
  return second ? std::string(
                      "\x89\x50\x4e\x47\x0d\x0a\x1a\x0a\x00\x00\x00\x0d\x49\x48\x44\x52\x00\x00\x00\x1f\x00\x00\x00\x04"
                      "\x08\x00\x00\x00\x00\x53\xd4\xbb\xbd\x00\x00\x00\x38\x49\x44\x41\x54\x78\xda\x63\x68\xb8\xc7\xcf"
                      "\x00\x01\xff\xb9\x40\xe0\x04\x17\x0a\x60\x98\xc0\x2a\x00\x96\xad\x60\x85\xc8\xa3\x29\x60\x58\xa0"
                      "\x03\x91\xff\xc0\x05\x95\x47\x55\xc0\xb0\x21\x18\x22\x9f\x21\x00\x93\x47\x51\x00\x00\x33\xc5\x10"
                      "\x05\x73\xfe\xca\x28\x00\x00\x00\x00\x49\x45\x4e\x44\xae\x42\x60\x82",
                      113)
                : std::string(
                      "\x89\x50\x4e\x47\x0d\x0a\x1a\x0a\x00\x00\x00\x0d\x49\x48\x44\x52\x00\x00\x00\x1f\x00\x00\x00\x04"
                      "\x08\x00\x00\x00\x00\x53\xd4\xbb\xbd\x00\x00\x00\x37\x49\x44\x41\x54\x78\xda\x63\x70\x70\xe2\x67"
                      "\x80\x80\xff\x5c\x20\x70\x82\x0b\x05\x30\x04\x64\x42\xe4\x2b\x58\x21\xf2\x68\x0a\x18\x12\x26\x40"
                      "\xe4\x3f\x70\x41\xe5\x51\x15\x30\x14\x6c\x87\xc8\x67\x08\xc0\xe4\x51\x14\x00\x00\xdf\xdf\x0f\x92"
                      "\xcb\x90\x98\x0b\x00\x00\x00\x00\x49\x45\x4e\x44\xae\x42\x60\x82",
                      112);
}

const Skeleton& Oxford() {
  static const Skeleton skeleton(parmg::fuzz::ScratchDir("navtech_polar") / "oxford",
                                 {
                                     {"radar.timestamps", "1000000 1\n1040000 1\n"},
                                     {"radar/1000000.png", OxfordPng(false)},
                                     {"radar/1040000.png", OxfordPng(true)},
                                     {"gt/radar_odometry.csv",
                                      "source_timestamp,destination_timestamp,x,y,z,roll,pitch,yaw,source_radar_"
                                      "timestamp,destination_radar_timestamp\n"
                                      "0,0,1.0,0.0,0,0,0,0.0,1000000,0\n"
                                      "0,0,1.0,0.1,0,0,0,0.01,2000000,1000000\n"},
                                 });
  return skeleton;
}

const Skeleton& Radiate() {
  static const std::string png = std::string(
      "\x89\x50\x4e\x47\x0d\x0a\x1a\x0a\x00\x00\x00\x0d\x49\x48\x44\x52\x00\x00\x01\x90\x00\x00\x00\x06\x08\x00\x00\x00"
      "\x00\xc8\x9c\x97\xfa\x00\x00\x00\x25\x49\x44\x41\x54\x78\xda\x63\xe0\x1a\x05\x83\x0a\x30\x8c\x06\xc1\x68\x84\x8c"
      "\x82\x81\x8e\x90\x13\xa3\xe1\x3c\x9a\x43\x46\x23\x64\x14\x50\x05\x00\x00\xe2\x7f\x5e\x7f\x84\x39\x59\xbf\x00\x00"
      "\x00\x00\x49\x45\x4e\x44\xae\x42\x60\x82",
      94);
  static const Skeleton skeleton(
      parmg::fuzz::ScratchDir("navtech_polar") / "radiate",
      {
          {"Navtech_Polar.txt", "Frame: 000001 Time: 10.000000400\nFrame: 000002 Time: 10.200000600\n"},
          {"Navtech_Polar/000001.png", png},
          {"Navtech_Polar/000002.png", png},
          {"derived/kiss_icp_lidar_poses.txt",
           "# frame time T_world_lidar\n1 9.5 1 0 0 0 0 1 0 0 0 0 1 0\n"
           "2 10.5 1 0 0 0 0 1 0 1 0 0 1 0\n"},
          {"config/config.yaml", "sync:\n  lidar: 0.25\nradar_calib:\n  range_res: 0.5\n"},
      });
  return skeleton;
}

}  // namespace

PARMG_FUZZ_TARGET(navtech_polar) {
  const std::uint8_t selector = input.TakeByte();
  const bool oxford = selector % 2 == 0;
  const Skeleton& skeleton = oxford ? Oxford() : Radiate();
  const auto replaced = skeleton.Replace((selector / 2) % skeleton.size(), input.Rest());
  input.ErrorsStartWith(skeleton.root().string());
  const double range_step_m = oxford && (selector & 0x80) != 0 ? 0.0 : 0.5;
  const parmg::NavtechFolder folder = parmg::OpenNavtechFolder(skeleton.root(), range_step_m);
  using parmg::fuzz::Require;
  Require(folder.files.size() == folder.stamps_us.size() && !folder.files.empty(), "a stamp per listed image");
  Require(folder.range_step_m > 0.0, "a positive range step");
  for (std::size_t i = 0; i < folder.files.size(); ++i) {
    Require(i == 0 || folder.stamps_us[i - 1] < folder.stamps_us[i], "stamps that increase");
    const parmg::NavtechSweep s = parmg::ReadNavtechSweep(folder, i);
    Require(!s.azimuth_rad.empty() && s.azimuth_rad.size() == s.azimuth_us.size(), "a time per azimuth");
    Require(s.power.size() == s.azimuth_rad.size() * static_cast<std::size_t>(s.range_bins), "a row per azimuth");
    for (std::size_t a = 0; a < s.azimuth_rad.size(); ++a) {
      Require(s.azimuth_rad[a] >= 0.0 && s.azimuth_rad[a] < 2.0 * M_PI, "azimuths within one turn");
      Require(a == 0 || (s.azimuth_rad[a - 1] < s.azimuth_rad[a] && s.azimuth_us[a - 1] <= s.azimuth_us[a]),
              "azimuths in sweep order");
    }
  }
  const parmg::RadarPoseTrack poses = parmg::ReadNavtechPoses(folder);
  Require(poses.first_us() < poses.last_us(), "at least two poses");
  for (const std::int64_t t : {poses.first_us(), (poses.first_us() / 2 + poses.last_us() / 2), poses.last_us()}) {
    Require(poses.At(t, skeleton.root().string()).matrix().allFinite(), "finite poses");
  }
}
