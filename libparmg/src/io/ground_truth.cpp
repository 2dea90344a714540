// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/io/ground_truth.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "parmg/core/accuracy.hpp"
#include "parmg/core/error.hpp"
#include "parmg/core/grid_walk.hpp"
#include "parmg/io/map_writers.hpp"
#include "parmg/model/model_helpers.hpp"
#include "yaml_file.hpp"

namespace parmg {

namespace fs = std::filesystem;

bool GroundTruthRaster::OccupiedAt(double x_m, double y_m) const {
  const double c = std::floor((x_m - origin_x_m) / resolution_m);
  const double r = std::floor((y_m - origin_y_m) / resolution_m);
  if (c < 0 || r < 0 || c >= static_cast<double>(width) || r >= static_cast<double>(height)) return false;
  return occupied[static_cast<std::size_t>(static_cast<std::int64_t>(r) * width + static_cast<std::int64_t>(c))] != 0;
}

void WriteGroundTruth(const fs::path& dir, const GroundTruthRaster& raster,
                      const std::vector<GroundTruthObject>& objects) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw InputError(dir.string() + ": cannot create: " + ec.message());
  cv::Mat image(static_cast<int>(raster.height), static_cast<int>(raster.width), CV_8UC1);
  for (std::int64_t r = 0; r < raster.height; ++r) {
    auto* row = image.ptr<std::uint8_t>(static_cast<int>(raster.height - 1 - r));  // image top = max y
    for (std::int64_t c = 0; c < raster.width; ++c)
      row[c] = raster.occupied[static_cast<std::size_t>(r * raster.width + c)] ? 0 : 254;
  }
  WriteFileAtomicallyAt(dir / "static.pgm", [&](const fs::path& tmp) {
    std::vector<std::uint8_t> bytes;
    if (!cv::imencode(".pgm", image, bytes)) return false;
    std::ofstream out(tmp, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    return static_cast<bool>(out);
  });
  WriteFileAtomically(dir / "static.yaml", [&](std::ostream& out) {
    out << "# Static ground truth of a simulated scene (ROS map_server format), world frame.\n"
        << "image: static.pgm\n"
        << fmt::format("resolution: {}\n", raster.resolution_m)
        << fmt::format("origin: [{}, {}, 0.0]\n", raster.origin_x_m, raster.origin_y_m) << "negate: 0\n"
        << "occupied_thresh: 0.65\nfree_thresh: 0.196\n";
  });
  WriteFileAtomically(dir / "dynamic_objects.csv", [&](std::ostream& out) {
    out << "timestamp_us,instance,category,x,y,yaw,length,width,height\n";
    for (const GroundTruthObject& o : objects) {
      out << fmt::format("{},{},{},{:.4f},{:.4f},{:.6f},{:.3f},{:.3f},{:.3f}\n", o.stamp_us, o.instance, o.category,
                         o.x_m, o.y_m, o.yaw_rad, o.length_m, o.width_m, o.height_m);
    }
  });
}

GroundTruth::GroundTruth(const fs::path& dir) : dir_(dir) {
  const fs::path yaml_path = dir / "static.yaml";
  const YAML::Node y = LoadYamlFile(yaml_path,
                                    "missing (a ground-truth folder holds static.yaml, static.pgm, "
                                    "dynamic_objects.csv)");
  try {
    raster_.resolution_m = y["resolution"].as<double>();
    const auto origin = y["origin"].as<std::vector<double>>();
    if (origin.size() < 2) throw InputError(yaml_path.string() + ": key 'origin' needs [x, y, yaw]");
    raster_.origin_x_m = origin[0];
    raster_.origin_y_m = origin[1];
  } catch (const YAML::Exception& e) {
    throw InputError(yaml_path.string() +
                     ": keys 'resolution' and 'origin' must be a number and [x, y, yaw]: " + e.what());
  }
  if (!(raster_.resolution_m > 0.0) || !std::isfinite(raster_.resolution_m))
    throw InputError(yaml_path.string() + ": key 'resolution' must be > 0");
  const fs::path pgm = dir / "static.pgm";
  const cv::Mat image = cv::imread(pgm.string(), cv::IMREAD_GRAYSCALE);
  if (image.empty()) throw InputError(pgm.string() + ": missing or not an image");
  raster_.width = image.cols;
  raster_.height = image.rows;
  raster_.occupied.assign(static_cast<std::size_t>(raster_.width * raster_.height), 0);
  for (std::int64_t r = 0; r < raster_.height; ++r) {
    const auto* row = image.ptr<std::uint8_t>(static_cast<int>(raster_.height - 1 - r));
    for (std::int64_t c = 0; c < raster_.width; ++c)
      raster_.occupied[static_cast<std::size_t>(r * raster_.width + c)] = row[c] < 128 ? 1 : 0;
  }

  const fs::path csv = dir / "dynamic_objects.csv";
  std::ifstream in(csv);
  if (!in) throw InputError(csv.string() + ": missing");
  std::string line;
  std::getline(in, line);
  if (line.rfind("timestamp_us,instance,category,x,y,yaw,length,width,height", 0) != 0)
    throw InputError(csv.string() +
                     ": line 1: expected the header timestamp_us,instance,category,x,y,yaw,length,width,height");
  for (int number = 2; std::getline(in, line); ++number) {
    if (line.empty()) continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) cells.push_back(cell);
    if (cells.size() != 9)
      throw InputError(fmt::format("{}: line {}: expected 9 values, found {}", csv.string(), number, cells.size()));
    GroundTruthObject o;
    try {
      std::size_t used = 0;
      o.stamp_us = std::stoll(cells[0], &used);
      double* values[] = {&o.x_m, &o.y_m, &o.yaw_rad, &o.length_m, &o.width_m, &o.height_m};
      for (int k = 0; k < 6; ++k) {
        *values[k] = std::stod(cells[static_cast<std::size_t>(3 + k)], &used);
        if (!std::isfinite(*values[k])) throw std::invalid_argument("not finite");
      }
    } catch (const std::exception&) {
      throw InputError(fmt::format("{}: line {}: a value is not a finite number: {}", csv.string(), number, line));
    }
    o.instance = cells[1];
    o.category = cells[2];
    auto& track = tracks_[o.instance];
    if (!track.empty() && o.stamp_us <= track.back().stamp_us)
      throw InputError(
          fmt::format("{}: line {}: timestamps of instance {} must increase", csv.string(), number, o.instance));
    track.push_back(o);
  }
}

void GroundTruth::ObjectsAt(std::int64_t stamp_us, std::vector<OrientedBox>& boxes) const {
  boxes.clear();
  for (const auto& [instance, track] : tracks_) {
    const auto it = std::lower_bound(track.begin(), track.end(), stamp_us,
                                     [](const GroundTruthObject& o, std::int64_t t) { return o.stamp_us < t; });
    GroundTruthObject o;
    if (it == track.end()) {
      if (stamp_us - track.back().stamp_us > 60000) continue;
      o = track.back();
    } else if (it == track.begin()) {
      if (it->stamp_us - stamp_us > 60000) continue;
      o = *it;
    } else {
      const GroundTruthObject& a = *(it - 1);
      const GroundTruthObject& b = *it;
      const double w = static_cast<double>(stamp_us - a.stamp_us) / static_cast<double>(b.stamp_us - a.stamp_us);
      o = a;
      o.x_m = a.x_m + w * (b.x_m - a.x_m);
      o.y_m = a.y_m + w * (b.y_m - a.y_m);
      o.yaw_rad = a.yaw_rad + w * std::remainder(b.yaw_rad - a.yaw_rad, 2 * M_PI);
    }
    boxes.push_back(OrientedBox{o.x_m, o.y_m, std::cos(o.yaw_rad), std::sin(o.yaw_rad), o.length_m / 2, o.width_m / 2});
  }
}

double RadarFieldOfView::RangeAt(double deg) const {
  double r = 0.0;
  if (deg <= near_half_fov_deg && !near_range_at_deg.empty()) {
    r = ism::PiecewiseLinear(near_range_at_deg, near_range_m, deg);  // the reference model's own table lookup
  }
  if (deg <= far_half_fov_deg) r = std::max(r, far_range_m);
  return std::min(r, range_gate_m);
}

RadarRays RadarRayFan(const RadarFieldOfView& fov, double resolution_m) {
  RadarRays rays;
  const double half_fov = std::max(fov.near_half_fov_deg, fov.far_half_fov_deg);
  for (double a = 0.0; a <= half_fov; a += 0.5) rays.max_range_m = std::max(rays.max_range_m, fov.RangeAt(a));
  rays.max_range_m = std::max(rays.max_range_m, fov.RangeAt(half_fov));
  if (rays.max_range_m <= 0.0) return rays;
  const double step = 0.5 * resolution_m / rays.max_range_m;
  const auto n = static_cast<std::int64_t>(std::ceil(2.0 * half_fov * M_PI / 180.0 / step));
  for (std::int64_t i = 0; i <= n; ++i) {
    const double a = -half_fov * M_PI / 180.0 + static_cast<double>(i) * step;
    const double range = fov.RangeAt(std::abs(a) * 180.0 / M_PI);
    if (range <= 0.0) continue;
    rays.sin.push_back(std::sin(a));
    rays.cos.push_back(std::cos(a));
    rays.range.push_back(range);
  }
  return rays;
}

VisibleGroundTruth::VisibleGroundTruth(std::shared_ptr<const GroundTruth> truth, double resolution_m,
                                       RadarFieldOfView fov)
    : truth_(std::move(truth)), res_(resolution_m), fov_(std::move(fov)) {
  if (!truth_ || !(res_ > 0.0) || !std::isfinite(res_))
    throw std::invalid_argument("VisibleGroundTruth: needs ground truth and a positive resolution");
  if (fov_.near_range_at_deg.size() != fov_.near_range_m.size())
    throw std::invalid_argument("VisibleGroundTruth: near_range_at_deg and near_range_m differ in length");
  const GroundTruthRaster& g = truth_->raster();
  const double x0 = g.origin_x_m, y0 = g.origin_y_m;
  const double x1 = x0 + static_cast<double>(g.width) * g.resolution_m;
  const double y1 = y0 + static_cast<double>(g.height) * g.resolution_m;
  gx0_ = static_cast<std::int64_t>(std::floor(x0 / res_));
  gy0_ = static_cast<std::int64_t>(std::floor(y0 / res_));
  w_ = static_cast<std::int64_t>(std::ceil(x1 / res_)) - gx0_;
  h_ = static_cast<std::int64_t>(std::ceil(y1 / res_)) - gy0_;
  occupied_.assign(static_cast<std::size_t>(w_ * h_), 0);
  labels_.assign(occupied_.size(), kUnseen);
  seen_us_.assign(occupied_.size(), 0);
  // Every map cell that a raster cell overlaps: its extent less a hair at both ends, so that an
  // edge that lands on a map cell's edge up to rounding (origins like -79.9 m) does not reach into
  // the next cell.
  const double eps = 1e-6 * std::min(res_, g.resolution_m);
  auto cells_of = [&](double lo) {
    return std::pair<std::int64_t, std::int64_t>{
        static_cast<std::int64_t>(std::floor((lo + eps) / res_)),
        static_cast<std::int64_t>(std::floor((lo + g.resolution_m - eps) / res_))};
  };
  for (std::int64_t r = 0; r < g.height; ++r) {
    const auto [cy0, cy1] = cells_of(y0 + static_cast<double>(r) * g.resolution_m);
    for (std::int64_t c = 0; c < g.width; ++c) {
      if (!g.occupied[static_cast<std::size_t>(r * g.width + c)]) continue;
      const auto [cx0, cx1] = cells_of(x0 + static_cast<double>(c) * g.resolution_m);
      for (std::int64_t yy = std::max<std::int64_t>(0, cy0 - gy0_); yy <= std::min(h_ - 1, cy1 - gy0_); ++yy)
        for (std::int64_t xx = std::max<std::int64_t>(0, cx0 - gx0_); xx <= std::min(w_ - 1, cx1 - gx0_); ++xx)
          occupied_[static_cast<std::size_t>(yy * w_ + xx)] = 1;
    }
  }
  // Rays at most half a cell apart at the farthest range.
  const RadarRays rays = RadarRayFan(fov_, res_);
  ray_sin_ = rays.sin;
  ray_cos_ = rays.cos;
  ray_range_ = rays.range;
  max_range_m_ = rays.max_range_m;
}

void VisibleGroundTruth::CheckCovers(std::int64_t stamp_us, double x_m, double y_m) const {
  const GroundTruthRaster& g = truth_->raster();
  const double x0 = g.origin_x_m, y0 = g.origin_y_m;
  const double x1 = x0 + static_cast<double>(g.width) * g.resolution_m;
  const double y1 = y0 + static_cast<double>(g.height) * g.resolution_m;
  const double reach = max_range_m_;
  if (!(x_m - reach >= x0 && x_m + reach <= x1 && y_m - reach >= y0 && y_m + reach <= y1)) {
    throw InputError(fmt::format(
        "{}: the ground truth covers x {:.1f} ... {:.1f} m, y {:.1f} ... {:.1f} m, but the radar at ({:.1f}, {:.1f}) m "
        "at {} us sees {:.0f} m around it: it does not cover the scene",
        (truth_->dir() / "static.yaml").string(), x0, x1, y0, y1, x_m, y_m, stamp_us, reach));
  }
}

void VisibleGroundTruth::AddScan(std::int64_t stamp_us, double x_m, double y_m, double yaw_rad) {
  CheckCovers(stamp_us, x_m, y_m);
  const double reach = max_range_m_;
  ++scans_;
  // The moving objects at this time: bit 1 of the cells whose centre they hold (and of the cell
  // of their own centre, so that no object is thinner than the grid).
  const double range_sq = (reach + 10.0) * (reach + 10.0);
  truth_->ObjectsAt(stamp_us, boxes_);
  for (const OrientedBox& b : boxes_) {
    if ((b.x_m - x_m) * (b.x_m - x_m) + (b.y_m - y_m) * (b.y_m - y_m) > range_sq) continue;
    const double ext = b.half_length_m + b.half_width_m;
    const auto cx0 = std::max<std::int64_t>(0, static_cast<std::int64_t>(std::floor((b.x_m - ext) / res_)) - gx0_);
    const auto cx1 = std::min<std::int64_t>(w_ - 1, static_cast<std::int64_t>(std::floor((b.x_m + ext) / res_)) - gx0_);
    const auto cy0 = std::max<std::int64_t>(0, static_cast<std::int64_t>(std::floor((b.y_m - ext) / res_)) - gy0_);
    const auto cy1 = std::min<std::int64_t>(h_ - 1, static_cast<std::int64_t>(std::floor((b.y_m + ext) / res_)) - gy0_);
    auto mark = [&](std::int64_t cx, std::int64_t cy) {
      const auto i = static_cast<std::size_t>(cy * w_ + cx);
      if ((occupied_[i] & 2U) == 0) {
        occupied_[i] |= 2U;
        box_cells_.push_back(i);
      }
    };
    for (std::int64_t cy = cy0; cy <= cy1; ++cy) {
      for (std::int64_t cx = cx0; cx <= cx1; ++cx) {
        if (b.Contains((static_cast<double>(cx + gx0_) + 0.5) * res_, (static_cast<double>(cy + gy0_) + 0.5) * res_))
          mark(cx, cy);
      }
    }
    const auto bx = static_cast<std::int64_t>(std::floor(b.x_m / res_)) - gx0_;
    const auto by = static_cast<std::int64_t>(std::floor(b.y_m / res_)) - gy0_;
    if (Inside(bx, by)) mark(bx, by);
  }

  // Each ray through the grid cell by cell, up to its range or the grid's edge. Past its first
  // occupied cell a ray sees nothing: the cells there that no ray has seen are hidden.
  const double cyaw = std::cos(yaw_rad), syaw = std::sin(yaw_rad);
  for (std::size_t k = 0; k < ray_range_.size(); ++k) {
    const double dx = cyaw * ray_cos_[k] - syaw * ray_sin_[k];
    const double dy = syaw * ray_cos_[k] + cyaw * ray_sin_[k];
    double blocked_at = -1.0;  // where the ray left its first occupied cell
    WalkGridCells(x_m, y_m, dx, dy, res_, 0.0, ray_range_[k],
                  [&](std::int64_t gx, std::int64_t gy, double enter, double exit) {
                    const std::int64_t cx = gx - gx0_, cy = gy - gy0_;
                    if (!Inside(cx, cy)) return true;
                    const auto i = static_cast<std::size_t>(cy * w_ + cx);
                    if (blocked_at >= 0.0) {
                      if (enter > blocked_at + kHiddenDepth_m) return true;
                      if (labels_[i] == kUnseen) labels_[i] = kHidden;
                      return false;
                    }
                    if (occupied_[i] == 0) {
                      labels_[i] = kVisibleFree;
                      return false;
                    }
                    if ((occupied_[i] & 1U) != 0) {
                      labels_[i] = kVisibleSurface;
                    } else {
                      labels_[i] = kMovingSurface;
                      seen_us_[i] = stamp_us;
                    }
                    blocked_at = exit;  // the first occupied cell ends what the ray sees
                    return false;
                  });
  }
  for (const std::size_t i : box_cells_) occupied_[i] &= 1U;
  box_cells_.clear();
}

void VisibleGroundTruth::Label(const EgoGrid& view, std::vector<std::uint8_t>& labels) const {
  labels.assign(static_cast<std::size_t>(view.size_cells * view.size_cells), kUnseen);
  ForEachViewCell(view, [&](std::size_t k, double x, double y) {
    const auto gx = static_cast<std::int64_t>(std::floor(x / res_)) - gx0_;
    const auto gy = static_cast<std::int64_t>(std::floor(y / res_)) - gy0_;
    if (!Inside(gx, gy)) return;
    const auto i = static_cast<std::size_t>(gy * w_ + gx);
    std::uint8_t label = labels_[i];
    if (label == kMovingSurface)
      label = view.stamp_us - seen_us_[i] <= kMovingSurfaceKeep_us ? kVisibleSurface : kUnseen;
    labels[k] = label;
  });
}

}  // namespace parmg
