// SPDX-License-Identifier: BSD-3-Clause
// The sequence-directory reader (libparmg/src/io/sequence_dir.cpp). Two minimal valid directories,
// Cartesian and polar detections; the first byte chooses the directory and which of its three
// files (sequence.yaml, ego_poses.csv, detections.csv) the rest of the input replaces.
#include <cmath>

#include "fuzz_target.hpp"
#include "parmg/io/sequence_dir.hpp"

namespace {

using parmg::fuzz::Skeleton;

const Skeleton& Cartesian() {
  static const Skeleton skeleton(parmg::fuzz::ScratchDir("sequence_dir") / "cartesian",
                                 {
                                     {"sequence.yaml",
                                      "name: street\n"
                                      "sensors:\n"
                                      "  - {name: FRONT, translation: [3.4, 0.0, 0.5], rotation: [1, 0, 0, 0]}\n"
                                      "  - {name: LEFT, translation: [2.4, 0.8, 0.7], rotation: "
                                      "[0.7071067811865476, 0, 0, 0.7071067811865476], model: umrr_ism}\n"},
                                     {"ego_poses.csv",
                                      "timestamp_us,x,y,z,qw,qx,qy,qz\n"
                                      "0,0.000,0,0,1,0,0,0\n"
                                      "100000,0.500,0,0,1,0,0,0\n"
                                      "200000,1.000,0.1,0,0.9998,0,0,0.02\n"},
                                     {"detections.csv",
                                      "timestamp_us,sensor,x,y,z,rcs,vx_comp,vy_comp,dyn_prop,ambig_state,"
                                      "invalid_state,pdh0,id,snr\n"
                                      "0,FRONT,22.45,5.82,0,4.0,-0.21,0.19,1,3,0,1,7,12\n"
                                      "0,FRONT,18.88,5.90,0,4.5,0.17,-0.20,1,3,0,1,8,9\n"
                                      "# a comment line\n"
                                      "50000,LEFT,5.2,-1.0,0.1,-3.5,0.0,0.0,0,3,0,1,9,20\n"
                                      "150000,FRONT,12.0,-2.5,0,10.0,4.5,0.0,0,3,0,1,10,15\n"},
                                 });
  return skeleton;
}

const Skeleton& Polar() {
  static const Skeleton skeleton(parmg::fuzz::ScratchDir("sequence_dir") / "polar",
                                 {
                                     {"sequence.yaml",
                                      "name: umrr\n"
                                      "sensors:\n"
                                      "  - {name: CORNER_LEFT, translation: [3.5, 0.8, 0.5], rotation: "
                                      "[0.9238795325112867, 0, 0, 0.3826834323650898], model: umrr_ism}\n"
                                      "  - {name: CORNER_RIGHT, translation: [3.5, -0.8, 0.5], rotation: "
                                      "[0.9238795325112867, 0, 0, -0.3826834323650898]}\n"},
                                     {"ego_poses.csv",
                                      "timestamp_us,x,y,z,qw,qx,qy,qz\n"
                                      "0,0.000,0,0,1,0,0,0\n"
                                      "100000,0.500,0,0,1,0,0,0\n"
                                      "200000,1.000,0,0,1,0,0,0\n"},
                                     {"detections.csv",
                                      "timestamp_us,sensor,range_m,azimuth_deg,elevation_deg,radial_speed_mps,rcs_m2\n"
                                      "0,CORNER_LEFT,5.199,44.466,4.069,-0.029,5.332\n"
                                      "0,CORNER_LEFT,5.221,39.915,3.035,-0.458,4.589\n"
                                      "100000,CORNER_RIGHT,7.5,-20.0,0.0,-4.9,0.8\n"
                                      "200000,CORNER_LEFT,3.0,10.0,-1.0,0.0,12.0\n"},
                                 });
  return skeleton;
}

}  // namespace

PARMG_FUZZ_TARGET(sequence_dir) {
  const std::uint8_t selector = input.TakeByte();
  const Skeleton& skeleton = (selector / 3) % 2 == 0 ? Cartesian() : Polar();
  const auto replaced = skeleton.Replace(selector % 3, input.Rest());
  input.ErrorsStartWith(skeleton.root().string());
  const parmg::Sequence sequence = parmg::LoadSequenceDir(skeleton.root());
  using parmg::fuzz::Require;
  for (std::size_t i = 0; i < sequence.scans.size(); ++i) {
    const parmg::SequenceScan& s = sequence.scans[i];
    Require(i == 0 || sequence.scans[i - 1].scan.stamp_us <= s.scan.stamp_us, "scans in timestamp order");
    Require(!s.scan.detections.empty(), "every cycle has a detection");
    Require(s.world_from_ego.matrix().allFinite(), "finite ego poses");
    for (const parmg::RadarDetection& d : s.scan.detections) {
      Require(std::isfinite(d.x_m) && std::isfinite(d.y_m) && std::isfinite(d.z_m), "finite detections");
    }
  }
  for (const parmg::SequenceSensor& sensor : sequence.sensors) {
    Require(sensor.ego_from_sensor.matrix().allFinite(), "finite mounts");
  }
}
