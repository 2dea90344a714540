// SPDX-License-Identifier: BSD-3-Clause
// What a simulated scene is scored against: its annotations at the samples (sample_annotation and
// instance rows) and its ground truth for parmg (the static raster and the moving boxes).
#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "parmg/io/ground_truth.hpp"
#include "simulate_tables.hpp"

namespace parmg::sim::detail {

std::size_t AddAnnotations(const SimulateOptions& opt, const World& world, std::int64_t t0,
                           const std::vector<std::int64_t>& sample_stamps,
                           const std::vector<std::string>& sample_tokens, const std::vector<SweepRecord>& sweeps,
                           const SceneTokens& token, Tables& tables) {
  std::size_t annotations = 0;
  std::vector<std::vector<std::size_t>> key_frames_of(sample_stamps.size());
  for (std::size_t i = 0; i < sweeps.size(); ++i)
    if (sweeps[i].key_frame) key_frames_of[sweeps[i].sample].push_back(i);
  std::vector<std::vector<Json>> per_instance(world.instances.size());
  for (std::size_t j = 0; j < sample_stamps.size(); ++j) {
    const double t = static_cast<double>(sample_stamps[j] - t0) * 1e-6;
    const PlanarState ego = world.ego.At(t);
    std::vector<std::size_t> lidar_pts(world.instances.size(), 0), radar_pts(world.instances.size(), 0);
    for (const std::size_t i_sweep : key_frames_of[j]) {
      const SweepRecord& s = sweeps[i_sweep];
      for (const std::int32_t h : s.lidar_hits)
        if (h >= 0 && s.boxes[static_cast<std::size_t>(h)].instance >= 0)
          ++lidar_pts[static_cast<std::size_t>(s.boxes[static_cast<std::size_t>(h)].instance)];
      for (const ClusterTruth& c : s.truth)
        if (c.box >= 0 && s.boxes[static_cast<std::size_t>(c.box)].instance >= 0)
          ++radar_pts[static_cast<std::size_t>(s.boxes[static_cast<std::size_t>(c.box)].instance)];
    }
    for (std::size_t i = 0; i < world.instances.size(); ++i) {
      const Instance& inst = world.instances[i];
      const Box b = inst.BoxAt(t);
      if (std::hypot(b.center.x() - ego.x_m, b.center.y() - ego.y_m) > opt.annotation_range_m) continue;
      const double speed = inst.VelocityAt(t).norm();
      std::string attribute;
      if (inst.cls == ObjectClass::kPedestrian) {
        attribute = speed > 0.2 ? "pedestrian.moving" : "pedestrian.standing";
      } else {
        attribute = !inst.moving ? "vehicle.parked" : speed > 0.3 ? "vehicle.moving" : "vehicle.stopped";
      }
      per_instance[i].push_back(
          {{"token", token(fmt::format("sample_annotation/{}/{}", i, j))},
           {"sample_token", sample_tokens[j]},
           {"instance_token", token(fmt::format("instance/{}", i))},
           {"visibility_token", "4"},
           {"attribute_tokens", Json::array({tables.attribute_token.at(attribute)})},
           {"translation", Json::array({b.center.x(), b.center.y(), (b.z_min_m + b.z_max_m) / 2.0})},
           {"size", Json::array({2 * b.half_width_m, 2 * b.half_length_m, b.z_max_m - b.z_min_m})},
           {"rotation", Quaternion(Eigen::Quaterniond(Eigen::AngleAxisd(b.yaw_rad, Eigen::Vector3d::UnitZ())))},
           {"prev", ""},
           {"next", ""},
           {"num_lidar_pts", lidar_pts[i]},
           {"num_radar_pts", radar_pts[i]}});
    }
  }
  for (std::size_t i = 0; i < per_instance.size(); ++i) {
    auto& anns = per_instance[i];
    if (anns.empty()) continue;
    for (std::size_t n = 0; n < anns.size(); ++n) {
      if (n > 0) anns[n]["prev"] = anns[n - 1]["token"];
      if (n + 1 < anns.size()) anns[n]["next"] = anns[n + 1]["token"];
      tables.sample_annotation.push_back(anns[n]);
    }
    tables.instance.push_back({{"token", token(fmt::format("instance/{}", i))},
                               {"category_token", tables.category_token.at(CategoryName(world.instances[i].cls))},
                               {"nbr_annotations", anns.size()},
                               {"first_annotation_token", anns.front()["token"]},
                               {"last_annotation_token", anns.back()["token"]}});
    annotations += anns.size();
  }
  return annotations;
}

void WriteSceneGroundTruth(const SimulateOptions& opt, const World& world, std::int64_t t0, std::int64_t duration_us,
                           const SceneTokens& token, const std::string& scene_name) {
  GroundTruthRaster raster;
  raster.resolution_m = opt.ground_truth_resolution_m;
  double x0 = 1e18, y0 = 1e18, x1 = -1e18, y1 = -1e18;
  for (const PlanarState& s : world.ego.states) {
    x0 = std::min(x0, s.x_m), y0 = std::min(y0, s.y_m), x1 = std::max(x1, s.x_m), y1 = std::max(y1, s.y_m);
  }
  const double margin = 80.0;
  raster.origin_x_m = std::floor((x0 - margin) / raster.resolution_m) * raster.resolution_m;
  raster.origin_y_m = std::floor((y0 - margin) / raster.resolution_m) * raster.resolution_m;
  raster.width = static_cast<std::int64_t>(std::ceil((x1 + margin - raster.origin_x_m) / raster.resolution_m));
  raster.height = static_cast<std::int64_t>(std::ceil((y1 + margin - raster.origin_y_m) / raster.resolution_m));
  raster.occupied.assign(static_cast<std::size_t>(raster.width * raster.height), 0);
  for (const Box& b : world.statics) {
    const double radius = std::hypot(b.half_length_m, b.half_width_m);
    const auto c0 = std::max<std::int64_t>(
        0, static_cast<std::int64_t>((b.center.x() - radius - raster.origin_x_m) / raster.resolution_m));
    const auto c1 = std::min<std::int64_t>(
        raster.width - 1, static_cast<std::int64_t>((b.center.x() + radius - raster.origin_x_m) / raster.resolution_m));
    const auto r0 = std::max<std::int64_t>(
        0, static_cast<std::int64_t>((b.center.y() - radius - raster.origin_y_m) / raster.resolution_m));
    const auto r1 = std::min<std::int64_t>(
        raster.height - 1,
        static_cast<std::int64_t>((b.center.y() + radius - raster.origin_y_m) / raster.resolution_m));
    for (std::int64_t r = r0; r <= r1; ++r)
      for (std::int64_t c = c0; c <= c1; ++c) {
        const Eigen::Vector2d p(raster.origin_x_m + (static_cast<double>(c) + 0.5) * raster.resolution_m,
                                raster.origin_y_m + (static_cast<double>(r) + 0.5) * raster.resolution_m);
        if (b.Contains(p)) raster.occupied[static_cast<std::size_t>(r * raster.width + c)] = 1;
      }
  }
  std::vector<GroundTruthObject> objects;
  for (std::int64_t t = 0; t <= duration_us; t += 50000) {
    for (std::size_t i = 0; i < world.instances.size(); ++i) {
      const Instance& inst = world.instances[i];
      if (!inst.moving) continue;
      const Box b = inst.BoxAt(static_cast<double>(t) * 1e-6);
      objects.push_back(GroundTruthObject{t0 + t, token(fmt::format("instance/{}", i)), CategoryName(inst.cls),
                                          b.center.x(), b.center.y(), b.yaw_rad, 2 * b.half_length_m,
                                          2 * b.half_width_m, b.z_max_m - b.z_min_m});
    }
  }
  std::stable_sort(objects.begin(), objects.end(),
                   [](const GroundTruthObject& a, const GroundTruthObject& b) { return a.stamp_us < b.stamp_us; });
  WriteGroundTruth(opt.out / "parmg_ground_truth" / scene_name, raster, objects);
}

}  // namespace parmg::sim::detail
