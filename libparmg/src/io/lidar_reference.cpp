// SPDX-License-Identifier: BSD-3-Clause
// The LiDAR-visible reference: LiDAR rays cast in the plane, radar coverage, labels for a view.
#include "parmg/io/lidar_reference.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include <fmt/format.h>

#include "parmg/core/accuracy.hpp"
#include "parmg/core/grid_walk.hpp"

namespace parmg {

std::shared_ptr<const LidarReferenceInput> LidarReferenceFor(const NuScenesDataset& data, const std::string& scene,
                                                             std::string* why, const LidarReferenceOptions& options) {
  auto input = std::make_shared<LidarReferenceInput>();
  std::size_t listed = 0;
  for (NuScenesSweep& s : data.Scene(scene, "LIDAR_TOP", false).sweeps) {
    if (s.channel != "LIDAR_TOP") continue;
    ++listed;
    std::error_code ec;
    if (std::filesystem::is_regular_file(s.file, ec)) input->sweeps.push_back(std::move(s));
  }
  if (input->sweeps.empty()) {
    if (why != nullptr)
      *why = listed == 0
                 ? "the scene has no LIDAR_TOP sweep: mapped, not scored"
                 : fmt::format("none of the scene's {} LIDAR_TOP sweep files is on disk: mapped, not scored", listed);
    return nullptr;
  }
  input->annotations = data.Annotations(scene);
  input->options = options;
  return input;
}

std::vector<OrientedBox> MovingBoxesAt(const std::vector<NuScenesAnnotation>& annotations, std::int64_t stamp_us,
                                       double moving_mps, double margin_m) {
  std::vector<OrientedBox> boxes;
  for (std::size_t i = 0; i + 1 < annotations.size(); ++i) {
    const NuScenesAnnotation& a = annotations[i];
    const NuScenesAnnotation& b = annotations[i + 1];
    // Consecutive annotations of one instance around the time, and moving between them.
    if (a.instance != b.instance || stamp_us < a.stamp_us || stamp_us > b.stamp_us || b.stamp_us <= a.stamp_us)
      continue;
    const double dt_s = static_cast<double>(b.stamp_us - a.stamp_us) * 1e-6;
    if (!(std::hypot(b.x_m - a.x_m, b.y_m - a.y_m) > moving_mps * dt_s)) continue;
    const double w = static_cast<double>(stamp_us - a.stamp_us) * 1e-6 / dt_s;
    const double yaw = a.yaw_rad + w * std::remainder(b.yaw_rad - a.yaw_rad, 2 * M_PI);
    boxes.push_back(OrientedBox{a.x_m + w * (b.x_m - a.x_m), a.y_m + w * (b.y_m - a.y_m), std::cos(yaw), std::sin(yaw),
                                a.half_length_m + margin_m, a.half_width_m + margin_m});
  }
  return boxes;
}

LidarReference::LidarReference(std::shared_ptr<const LidarReferenceInput> input, double resolution_m,
                               RadarFieldOfView radar_fov, double x0_m, double y0_m, double x1_m, double y1_m)
    : input_(std::move(input)), res_(resolution_m), fov_(std::move(radar_fov)) {
  if (!input_ || !(res_ > 0.0) || !std::isfinite(res_) || !(x1_m > x0_m && y1_m > y0_m))
    throw std::invalid_argument("LidarReference: needs an input, a positive resolution and an extent");
  gx0_ = static_cast<std::int64_t>(std::floor(x0_m / res_));
  gy0_ = static_cast<std::int64_t>(std::floor(y0_m / res_));
  w_ = static_cast<std::int64_t>(std::ceil(x1_m / res_)) - gx0_;
  h_ = static_cast<std::int64_t>(std::ceil(y1_m / res_)) - gy0_;
  const auto cells = static_cast<std::size_t>(w_ * h_);
  covered_.assign(cells, 0);
  hits_.assign(cells, 0);
  passes_.assign(cells, 0);
  moving_us_.assign(cells, kNever);
  hit_in_.assign(cells, 0);
  passed_in_.assign(cells, 0);
  ended_in_.assign(cells, 0);
  ended_classes_.assign(cells, 0);
  rays_ = RadarRayFan(fov_, res_);
}

std::int64_t LidarReference::CellIndex(double x_m, double y_m) const {
  const auto cx = static_cast<std::int64_t>(std::floor(x_m / res_)) - gx0_;
  const auto cy = static_cast<std::int64_t>(std::floor(y_m / res_)) - gy0_;
  return cx >= 0 && cy >= 0 && cx < w_ && cy < h_ ? cy * w_ + cx : -1;
}

void LidarReference::AddScan(std::int64_t stamp_us, double x_m, double y_m, double yaw_rad) {
  // 1. The LiDAR up to this time, each sweep once.
  const std::vector<NuScenesSweep>& sweeps = input_->sweeps;
  for (; next_sweep_ < sweeps.size() && sweeps[next_sweep_].stamp_us <= stamp_us; ++next_sweep_) {
    const NuScenesSweep& s = sweeps[next_sweep_];
    if (s.file.extension() == ".csv") {
      ReadLidarCsv(s.file, points_);  // RADIATE's velo_lidar
    } else {
      ReadLidarPcdBin(s.file, points_);
    }
    AddSweep(s.stamp_us, s.world_from_ego, s.ego_from_sensor, points_);
  }
  // 2. What this radar scan could see.
  Cover(stamp_us, x_m, y_m, yaw_rad);
}

std::vector<Eigen::Vector2d> LidarReference::RecentSurfacePoints() const {
  std::vector<Eigen::Vector2d> out;
  for (const auto& sweep : recent_) out.insert(out.end(), sweep.begin(), sweep.end());
  return out;
}

std::uint8_t LidarReference::Classify(std::size_t i, std::int64_t stamp_us) const {
  if (moving_us_[i] != kNever && stamp_us - moving_us_[i] <= VisibleGroundTruth::kMovingSurfaceKeep_us)
    return kVisibleSurface;
  if (hits_[i] > 0 && hits_[i] >= passes_[i]) return kVisibleSurface;
  return passes_[i] > 0 ? kVisibleFree : kUnseen;
}

void LidarReference::Pass(std::size_t i, std::uint32_t sweep) {
  if (hit_in_[i] == sweep || passed_in_[i] == sweep) return;
  passed_in_[i] = sweep;
  if (passes_[i] < UINT16_MAX) ++passes_[i];
}

void LidarReference::AddSweep(std::int64_t stamp_us, const Eigen::Isometry3d& world_from_ego,
                              const Eigen::Isometry3d& ego_from_sensor, const std::vector<LidarPoint>& points) {
  const LidarReferenceOptions& opt = input_->options;
  const auto id = static_cast<std::uint32_t>(++sweeps_added_);
  const Eigen::Vector3d origin = (world_from_ego * ego_from_sensor).translation();
  const double z0 = ego_from_sensor.translation().z();  // the LiDAR's height in the ego frame
  const std::vector<OrientedBox> moving =
      MovingBoxesAt(input_->annotations, stamp_us, opt.moving_mps, opt.box_margin_m);
  // 1. Each return in the band hits its cell (a moving one where an annotated object moves); one
  //    ray a cell and height class (below, in or above the band) is enough.
  struct End {
    std::int64_t cell;
    double x, y, z;
  };
  std::vector<End> ends;
  ends.reserve(points.size() / 4);
  if (recent_.size() == kRecentSweeps) recent_.erase(recent_.begin());
  recent_.emplace_back();
  for (const LidarPoint& p : points) {
    const Eigen::Vector3d in_ego = ego_from_sensor * Eigen::Vector3d(p.x, p.y, p.z);
    if (std::hypot(in_ego.x(), in_ego.y()) < opt.own_vehicle_m) continue;
    const Eigen::Vector3d w = world_from_ego * in_ego;
    const std::int64_t c = CellIndex(w.x(), w.y());
    if (c < 0) continue;
    const auto i = static_cast<std::size_t>(c);
    const int height_class = in_ego.z() < opt.band_min_m ? 1 : in_ego.z() <= opt.band_max_m ? 2 : 4;
    if (height_class == 2) {
      recent_.back().emplace_back(w.x(), w.y());
      if (std::any_of(moving.begin(), moving.end(), [&](const OrientedBox& b) { return b.Contains(w.x(), w.y()); })) {
        moving_us_[i] = stamp_us;
      } else if (hit_in_[i] != id) {
        hit_in_[i] = id;
        if (hits_[i] < UINT16_MAX) ++hits_[i];
      }
    }
    if (ended_in_[i] != id) ended_in_[i] = id, ended_classes_[i] = 0;
    if ((ended_classes_[i] & height_class) != 0) continue;
    ended_classes_[i] = static_cast<std::uint8_t>(ended_classes_[i] | height_class);
    ends.push_back({c, w.x(), w.y(), in_ego.z()});
  }
  // 2. The rays pass the cells before their return where they run no higher than pass_max_m
  //    (higher, a ray says nothing of what stands below it); a return below the band passes its
  //    own cell too (the ground).
  for (const End& e : ends) {
    const double dx = e.x - origin.x(), dy = e.y - origin.y(), len = std::hypot(dx, dy);
    if (!(len > 1e-6)) continue;
    // The stretch of the ray at most pass_max_m high: heights run linearly from z0 to e.z.
    const double top = opt.pass_max_m;
    double t0 = 0.0, t1 = len;
    if (z0 > top && e.z > top) continue;
    if (z0 > top) t0 = len * (z0 - top) / (z0 - e.z);
    if (e.z > top) t1 = len * (top - z0) / (e.z - z0);
    WalkGridCells(origin.x(), origin.y(), dx / len, dy / len, res_, t0, t1,
                  [&](std::int64_t gx, std::int64_t gy, double, double) {
                    const std::int64_t cx = gx - gx0_, cy = gy - gy0_;
                    if (cx < 0 || cy < 0 || cx >= w_ || cy >= h_) return false;
                    const std::int64_t c = cy * w_ + cx;
                    if (c == e.cell) return true;
                    Pass(static_cast<std::size_t>(c), id);
                    return false;
                  });
    if (e.z < opt.band_min_m) Pass(static_cast<std::size_t>(e.cell), id);
  }
}

void LidarReference::Cover(std::int64_t stamp_us, double x_m, double y_m, double yaw_rad) {
  // The radar's rays against what the LiDAR knows so far: every cell before the first LiDAR
  // surface (a moving one while recent) is in the radar's view, that surface too; past it, out to
  // the ray's range, the cells are hidden from the radar unless another ray saw them.
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  for (std::size_t k = 0; k < rays_.range.size(); ++k) {
    const double dx = c * rays_.cos[k] - s * rays_.sin[k];
    const double dy = s * rays_.cos[k] + c * rays_.sin[k];
    double blocked_at = -1.0;
    WalkGridCells(x_m, y_m, dx, dy, res_, 0.0, rays_.range[k],
                  [&](std::int64_t gx, std::int64_t gy, double enter, double exit) {
                    const std::int64_t cx = gx - gx0_, cy = gy - gy0_;
                    if (cx < 0 || cy < 0 || cx >= w_ || cy >= h_) return true;
                    const auto i = static_cast<std::size_t>(cy * w_ + cx);
                    if (blocked_at >= 0.0) {
                      if (enter > blocked_at + VisibleGroundTruth::kHiddenDepth_m) return true;
                      if (covered_[i] == 0) covered_[i] = kRadarHidden;
                      return false;
                    }
                    covered_[i] = kRadarSeen;
                    if (Classify(i, stamp_us) == kVisibleSurface) blocked_at = exit;
                    return false;
                  });
  }
}

void LidarReference::Label(const EgoGrid& view, std::vector<std::uint8_t>& labels) const {
  labels.assign(static_cast<std::size_t>(view.size_cells * view.size_cells), kUnseen);
  ForEachViewCell(view, [&](std::size_t k, double x, double y) {
    const std::int64_t c = CellIndex(x, y);
    if (c < 0 || covered_[static_cast<std::size_t>(c)] == 0) return;
    if (covered_[static_cast<std::size_t>(c)] == kRadarHidden) {
      labels[k] = kHidden;
      return;
    }
    labels[k] = Classify(static_cast<std::size_t>(c), view.stamp_us);
  });
}

}  // namespace parmg
