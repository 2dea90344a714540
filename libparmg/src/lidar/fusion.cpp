// SPDX-License-Identifier: BSD-3-Clause
// Radar maps fused into LiDAR sweeps (parmg fuse, docs/lidar.md).
#include "parmg/lidar/fusion.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>

#include <fmt/format.h>
#include <pcl/common/transforms.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "parmg/core/error.hpp"
#include "parmg/core/rules.hpp"
#include "parmg/io/radar_pcd.hpp"
#include "parmg/mapping/mapper.hpp"
#include "parmg/pipeline/stage_clock.hpp"

namespace parmg::lidar {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using pipeline::StageClock;

double PlanarDistance(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.translation() - b.translation()).head<2>().norm();
}

double YawDifferenceDeg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  double d = YawOf(a) - YawOf(b);
  while (d > M_PI) d -= 2.0 * M_PI;
  while (d < -M_PI) d += 2.0 * M_PI;
  return d * 180.0 / M_PI;
}

}  // namespace

void ValidateMapPointOptions(const MapPointOptions& o) {
  if (!(o.resolution_m > 0.0) || !std::isfinite(o.resolution_m)) {
    throw InputError(fmt::format("--resolution {}: must be a positive number of metres", o.resolution_m));
  }
  if (o.downsample < 1 || o.downsample > 16)
    throw InputError(fmt::format("--downsample {}: must be 1 to 16", o.downsample));
  if (!(o.band_low <= o.band_high) || !(o.band_low > 0.0F) || !(o.band_high < 1.0F)) {
    throw InputError(fmt::format("--band {},{}: must be 0 < low <= high < 1", o.band_low, o.band_high));
  }
}

void MapPoints(const ScrollingLayers& layers, const Eigen::Isometry3d& world_from_ego,
               const Eigen::Vector3d& reference_view_in_ego, double edge_m, float occupied_z_m,
               const MapPointOptions& options, std::vector<MapPoint>& out) {
  out.clear();
  if (options.downsample < 1 || options.downsample > 16) {
    throw std::invalid_argument("MapPoints: downsample must be 1 to 16");  // row_slot below
  }
  const std::int64_t d = options.downsample;
  const std::int64_t side = layers.side_cells();
  const double res = layers.resolution_m();
  const double block_m = res * static_cast<double>(d);
  // The vehicle's position and heading in the plane (the map is planar).
  const double yaw = YawOf(world_from_ego);
  const double c = std::cos(yaw);
  const double s = std::sin(yaw);
  const double ox = world_from_ego.translation().x();
  const double oy = world_from_ego.translation().y();
  const Eigen::Vector3d ref = world_from_ego * reference_view_in_ego;
  const double half = edge_m / 2.0;
  const double reach = half * (std::abs(c) + std::abs(s));  // the turned square's bounding box
  // Blocks wholly inside the window, and whose centre can lie in the view's bounding box.
  const std::int64_t bx_first = std::max(FloorDiv(layers.origin_x() + d - 1, d),
                                         static_cast<std::int64_t>(std::floor((ref.x() - reach) / block_m)));
  const std::int64_t bx_last = std::min(FloorDiv(layers.origin_x() + side, d) - 1,
                                        static_cast<std::int64_t>(std::ceil((ref.x() + reach) / block_m)));
  const std::int64_t by_first = std::max(FloorDiv(layers.origin_y() + d - 1, d),
                                         static_cast<std::int64_t>(std::floor((ref.y() - reach) / block_m)));
  const std::int64_t by_last = std::min(FloorDiv(layers.origin_y() + side, d) - 1,
                                        static_cast<std::int64_t>(std::ceil((ref.y() + reach) / block_m)));
  const float* const st = layers.static_layer();
  const float* const dy_layer = layers.dynamic_layer();
  const float cells = static_cast<float>(d * d);
  // Slots by row and column (the ring buffer's wrap taken once per block row and column).
  thread_local std::vector<std::size_t> column_slot;
  column_slot.clear();
  for (std::int64_t gx = bx_first * d; gx < (bx_last + 1) * d; ++gx) {
    column_slot.push_back(static_cast<std::size_t>(PositiveMod(gx, side)));
  }
  for (std::int64_t by = by_first; by <= by_last; ++by) {
    const double cy = (static_cast<double>(by) + 0.5) * block_m;
    std::size_t row_slot[16];  // downsample <= 16 (checked by FuseScene)
    for (std::int64_t k = 0; k < d; ++k) {
      row_slot[k] = static_cast<std::size_t>(PositiveMod(by * d + k, side) * side);
    }
    for (std::int64_t bx = bx_first; bx <= bx_last; ++bx) {
      const double cx = (static_cast<double>(bx) + 0.5) * block_m;
      // In the view: the block's centre relative to the reference view, in the vehicle's axes.
      const double rx = cx - ref.x();
      const double ry = cy - ref.y();
      if (std::abs(c * rx + s * ry) > half || std::abs(-s * rx + c * ry) > half) continue;
      float sum = 0.0F;
      bool known = false;
      const std::size_t* const col = &column_slot[static_cast<std::size_t>((bx - bx_first) * d)];
      for (std::int64_t ky = 0; ky < d; ++ky) {
        for (std::int64_t kx = 0; kx < d; ++kx) {
          const std::size_t slot = row_slot[ky] + col[kx];
          const float l = ShownLogOdds(st[slot], dy_layer[slot]);
          known |= l != 0.0F;
          sum += l == 0.0F ? 0.5F : Logistic(l);
        }
      }
      if (!known) continue;  // unknown throughout: p = 0.5
      const float p = sum / cells;
      const bool occupied = p > options.band_high;
      if (!occupied && !(options.keep_empty && p < options.band_low)) continue;
      const double ex = c * (cx - ox) + s * (cy - oy);
      const double ey = -s * (cx - ox) + c * (cy - oy);
      out.push_back(
          MapPoint{static_cast<float>(ex), static_cast<float>(ey), occupied ? occupied_z_m : 0.0F, p, cx, cy});
    }
  }
}

void MapIntensities(const std::vector<float>& probabilities, std::vector<float>& intensities, IntensityRule rule,
                    std::vector<float>& out) {
  out.assign(probabilities.size(), 0.0F);
  if (intensities.empty() || probabilities.empty()) return;
  const std::size_t n = intensities.size();
  // The value at rank k of the sorted intensities: by a histogram where they are whole numbers
  // 0 … 255 (nuScenes stores them so), else by sorting.
  std::array<std::uint32_t, 257> below{};  // below[v]: how many are < v
  bool whole = true;
  for (const float v : intensities) {
    if (!(v >= 0.0F && v <= 255.0F) || v != std::floor(v)) {
      whole = false;
      break;
    }
    ++below[static_cast<std::size_t>(v) + 1];
  }
  if (whole) {
    for (std::size_t v = 1; v < below.size(); ++v) below[v] += below[v - 1];
  } else if (rule == IntensityRule::kQuantile) {
    std::sort(intensities.begin(), intensities.end());
  }
  const auto at_rank = [&](std::size_t k) {
    if (!whole) return intensities[k];
    const auto v = std::upper_bound(below.begin(), below.end(), static_cast<std::uint32_t>(k)) - below.begin() - 1;
    return static_cast<float>(v);
  };
  if (rule == IntensityRule::kMedian) {
    if (!whole) {
      std::nth_element(intensities.begin(), intensities.begin() + static_cast<std::ptrdiff_t>(n / 2),
                       intensities.end());
    }
    std::fill(out.begin(), out.end(), at_rank(n / 2));
    return;
  }
  // The radar points in probability order; a run of equal probabilities shares its mean rank u
  // in (0, 1) and gets the LiDAR intensity at quantile u (the inverse of the empirical CDF).
  const std::size_t m = probabilities.size();
  thread_local std::vector<std::uint32_t> order;
  order.resize(m);
  std::iota(order.begin(), order.end(), 0U);
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    return probabilities[a] < probabilities[b] || (probabilities[a] == probabilities[b] && a < b);
  });
  for (std::size_t first = 0; first < m;) {
    std::size_t last = first;
    while (last + 1 < m && probabilities[order[last + 1]] == probabilities[order[first]]) ++last;
    const double u = (static_cast<double>(first + last) / 2.0 + 0.5) / static_cast<double>(m);
    const auto k = std::min(n - 1, static_cast<std::size_t>(u * static_cast<double>(n)));
    const float value = at_rank(k);
    for (std::size_t i = first; i <= last; ++i) out[order[i]] = value;
    first = last + 1;
  }
}

namespace {

class SceneFuser {
 public:
  explicit SceneFuser(const FusionRequest& r) : r_(r) {
    if (r.radar == nullptr || r.lidar == nullptr || r.config == nullptr || !r.config_model) {
      throw std::invalid_argument("FuseScene: radar, lidar, config and config_model are required");
    }
    const pipeline::SceneInput& in = *r.radar;
    if (in.cycles.empty()) throw InputError("scene " + in.name + ": no radar sweeps");
    if (r.lidar->empty()) throw InputError("scene " + in.name + ": no LIDAR_TOP sweeps");
    ValidateMapPointOptions(r.points);
    MapperConfig mc = r.config->mapper;
    mc.resolution_m = r.points.resolution_m;
    ValidateMapperConfig(mc);
    std::vector<SensorSetup> sensors;
    const std::string label = SensorModelLabel(r.config->model);
    for (const SensorMount& m : in.mounts) {
      if (const auto own = r.sensor_models.find(m.name); own != r.sensor_models.end()) {
        sensors.push_back(SensorSetup{m.name, m.ego_from_sensor, own->second.model, own->second.label});
      } else {
        sensors.push_back(SensorSetup{m.name, m.ego_from_sensor, r.config_model, label});
      }
    }
    mapper_ = std::make_unique<Mapper>(mc, std::move(sensors));
    stamps_.reserve(in.cycles.size());
    for (const pipeline::Cycle& c : in.cycles) stamps_.push_back(c.stamp_us);
    // The frame clock: RADAR_FRONT where there is one (nuScenes), else the first channel with a
    // key frame, else the first.
    for (const pipeline::Cycle& c : in.cycles) {
      if (c.sensor == "RADAR_FRONT" || (c.key_frame && clock_channel_.empty())) clock_channel_ = c.sensor;
      if (clock_channel_ == "RADAR_FRONT") break;
    }
    if (clock_channel_.empty()) clock_channel_ = in.cycles.front().sensor;
    for (std::size_t i = 0; i < in.cycles.size(); ++i) {
      if (in.cycles[i].sensor != clock_channel_) continue;
      clock_cycles_.push_back(i);
      clock_stamps_.push_back(in.cycles[i].stamp_us);
    }
  }

  SceneFusion Run() {
    clock_ = StageClock();
    const auto t0 = Clock::now();
    const pipeline::SceneInput& in = *r_.radar;
    SceneFusion result;
    result.scene = in.name;
    result.radar_scans = in.cycles.size();
    result.frames.reserve(r_.lidar->size());
    const std::vector<NuScenesSweep>& sweeps = *r_.lidar;
    for (std::size_t j = 0; j < sweeps.size(); ++j) {
      if (j > 0 && sweeps[j].stamp_us < sweeps[j - 1].stamp_us) {
        throw InputError("scene " + in.name + ": LIDAR_TOP sweeps out of time order at sample_data '" +
                         sweeps[j].token + "'");
      }
      result.frames.push_back(FuseSweep(sweeps[j]));
      if (r_.on_progress) r_.on_progress(j + 1, sweeps.size());
    }
    clock_.Lap(t_.other);
    t_.total = std::chrono::duration<double>(Clock::now() - t0).count();
    result.timings = t_;
    return result;
  }

 private:
  // Integrates cycles [integrated_, end).
  void IntegrateUpTo(std::size_t end) {
    const pipeline::SceneInput& in = *r_.radar;
    for (; integrated_ < end; ++integrated_) {
      const pipeline::Cycle& c = in.cycles[integrated_];
      scan_.sensor = c.sensor;
      scan_.stamp_us = c.stamp_us;
      clock_.Lap(t_.other);
      if (c.pcd.empty()) {
        scan_.detections = c.detections;
      } else {
        scan_.detections = ReadRadarPcd(c.pcd).detections;
      }
      clock_.Lap(t_.radar_read);
      (void)mapper_->Integrate(scan_, c.world_from_ego);
      clock_.Lap(t_.integrate);
    }
  }

  FrameAlignment FuseSweep(const NuScenesSweep& sweep) {
    const pipeline::SceneInput& in = *r_.radar;
    const std::int64_t t = sweep.stamp_us;
    // Cycles [0, after) are at or before t; a run of cycles at one timestamp counts as one scan.
    const auto after = static_cast<std::size_t>(std::upper_bound(stamps_.begin(), stamps_.end(), t) - stamps_.begin());
    // The thesis's radar samples: the scans of the frame clock's channel (13 Hz in nuScenes).
    const auto clock_after = static_cast<std::size_t>(std::upper_bound(clock_stamps_.begin(), clock_stamps_.end(), t) -
                                                      clock_stamps_.begin());
    std::size_t pick = clock_after == 0 ? 0 : clock_after - 1;
    if (clock_after < clock_stamps_.size() &&
        (clock_after == 0 || clock_stamps_[clock_after] - t < t - clock_stamps_[clock_after - 1])) {
      pick = clock_after;
    }
    const std::size_t nearest = clock_cycles_[pick];
    // Its map holds every scan up to it, of every channel (a run at one timestamp counts as one).
    const auto nearest_end =
        static_cast<std::size_t>(std::upper_bound(stamps_.begin(), stamps_.end(), stamps_[nearest]) - stamps_.begin());
    const pipeline::Cycle& near = in.cycles[nearest];

    FrameAlignment a;
    a.token = sweep.token;
    a.stamp_us = t;
    a.key_frame = sweep.key_frame;
    a.nearest_radar_us = near.stamp_us;
    a.nearest_channel = near.sensor;
    a.nearest_dt_ms = static_cast<double>(t - near.stamp_us) / 1000.0;
    a.nearest_offset_m = PlanarDistance(near.world_from_ego, sweep.world_from_ego);
    a.nearest_yaw_deg = YawDifferenceDeg(sweep.world_from_ego, near.world_from_ego);
    a.causal_radar_us = after == 0 ? std::numeric_limits<std::int64_t>::min() : stamps_[after - 1];
    a.causal_age_ms =
        after == 0 ? std::numeric_limits<double>::quiet_NaN() : static_cast<double>(t - stamps_[after - 1]) / 1000.0;
    // How far the vehicle moved since the causal map's newest scan (the map is drawn at the
    // LiDAR's pose, so static structure is in place; this is how old its newest evidence is, in metres).
    a.causal_offset_m = after == 0 ? std::numeric_limits<double>::quiet_NaN()
                                   : PlanarDistance(in.cycles[after - 1].world_from_ego, sweep.world_from_ego);
    if (stamps_.size() > 1) {
      // The vehicle's speed from the radar poses on either side of the sweep (or the two nearest).
      const std::size_t hi = std::clamp<std::size_t>(after, 1, stamps_.size() - 1);
      const std::size_t lo = hi - 1;
      const double dt = static_cast<double>(stamps_[hi] - stamps_[lo]) / 1e6;
      if (dt > 0.0) {
        a.ego_speed_mps = PlanarDistance(in.cycles[hi].world_from_ego, in.cycles[lo].world_from_ego) / dt;
      }
    }

    // The map the rule gives, drawn at the pose the rule gives.
    const bool causal = r_.sync == SyncRule::kCausal;
    IntegrateUpTo(causal ? after : nearest_end);
    const Eigen::Isometry3d& drawn_at = causal ? sweep.world_from_ego : near.world_from_ego;
    if (integrated_ > 0) {
      const MapperConfig& mc = mapper_->config();
      MapPoints(mapper_->layers(), drawn_at, mc.reference_view_in_ego, mc.edge_m,
                static_cast<float>(mc.reference_view_in_ego.z()), r_.points, map_points_);
    } else {
      map_points_.clear();  // no radar scan yet: the sweep as it is
    }
    clock_.Lap(t_.map_points);

    ReadLidarPcdBin(sweep.file, points_);
    clock_.Lap(t_.lidar_read);
    a.lidar_points = points_.size();
    a.radar_points = map_points_.size();

    probabilities_.resize(map_points_.size());
    for (std::size_t i = 0; i < map_points_.size(); ++i) probabilities_[i] = map_points_[i].probability;
    intensities_.resize(points_.size());
    for (std::size_t i = 0; i < points_.size(); ++i) intensities_[i] = points_[i].intensity;
    MapIntensities(probabilities_, intensities_, r_.points.intensity, mapped_);
    clock_.Lap(t_.intensity);

    // Ego frame to the LIDAR_TOP frame, by PCL.
    ego_cloud_.clear();
    lidar_cloud_.clear();
    if (!map_points_.empty()) ego_cloud_.resize(map_points_.size());  // PCL warns about a resize to 0
    for (std::size_t i = 0; i < map_points_.size(); ++i) {
      pcl::PointXYZI& q = ego_cloud_[i];
      q.x = map_points_[i].x_m;
      q.y = map_points_[i].y_m;
      q.z = map_points_[i].z_m;
      q.intensity = mapped_[i];
    }
    const Eigen::Affine3f lidar_from_ego(sweep.ego_from_sensor.inverse().matrix().cast<float>());
    if (!ego_cloud_.empty()) pcl::transformPointCloud(ego_cloud_, lidar_cloud_, lidar_from_ego);
    const std::size_t n_lidar = points_.size();
    points_.resize(n_lidar + lidar_cloud_.size());
    for (std::size_t i = 0; i < lidar_cloud_.size(); ++i) {
      const pcl::PointXYZI& q = lidar_cloud_[i];
      points_[n_lidar + i] = LidarPoint{q.x, q.y, q.z, q.intensity, kRadarRing};
    }
    clock_.Lap(t_.transform);

    const fs::path out = r_.out_root / sweep.filename;
    std::error_code ec;
    if (out.has_parent_path() && !fs::is_directory(out.parent_path(), ec))
      fs::create_directories(out.parent_path(), ec);
    WriteLidarPcdBin(out, points_);
    clock_.Lap(t_.lidar_write);
    return a;
  }

  const FusionRequest& r_;
  std::unique_ptr<Mapper> mapper_;
  std::vector<std::int64_t> stamps_;
  std::string clock_channel_;               // the thesis's radar samples: this channel's scans
  std::vector<std::size_t> clock_cycles_;   // their cycle indices
  std::vector<std::int64_t> clock_stamps_;  // and timestamps
  std::size_t integrated_ = 0;
  FusionTimings t_;
  StageClock clock_;
  // Scratch, reused across sweeps.
  RadarScan scan_;
  std::vector<MapPoint> map_points_;
  std::vector<LidarPoint> points_;
  std::vector<float> probabilities_, intensities_, mapped_;
  pcl::PointCloud<pcl::PointXYZI> ego_cloud_, lidar_cloud_;
};

}  // namespace

SceneFusion FuseScene(const FusionRequest& request) {
  return SceneFuser(request).Run();
}

std::string AlignmentCsv(const SceneFusion& fusion) {
  std::string csv =
      "lidar_token,timestamp_us,key_frame,lidar_points,radar_points,nearest_radar_us,nearest_channel,nearest_dt_ms,"
      "nearest_offset_m,nearest_yaw_deg,causal_radar_us,causal_age_ms,causal_offset_m,ego_speed_mps\n";
  for (const FrameAlignment& a : fusion.frames) {
    const bool none = a.causal_radar_us == std::numeric_limits<std::int64_t>::min();
    csv +=
        fmt::format("{},{},{},{},{},{},{},{:.3f},{:.4f},{:.4f},{},{},{},{:.3f}\n", a.token, a.stamp_us,
                    a.key_frame ? 1 : 0, a.lidar_points, a.radar_points, a.nearest_radar_us, a.nearest_channel,
                    a.nearest_dt_ms, a.nearest_offset_m, a.nearest_yaw_deg,
                    none ? "" : std::to_string(a.causal_radar_us), none ? "" : fmt::format("{:.3f}", a.causal_age_ms),
                    none ? "" : fmt::format("{:.4f}", a.causal_offset_m), a.ego_speed_mps);
  }
  return csv;
}

}  // namespace parmg::lidar
