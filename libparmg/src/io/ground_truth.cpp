// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/io/ground_truth.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "parmg/core/error.hpp"
#include "parmg/io/map_writers.hpp"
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

GroundTruth::GroundTruth(const fs::path& dir) {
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

void GroundTruth::Label(const EgoGrid& view, std::vector<std::uint8_t>& occupied) const {
  const std::int64_t n = view.size_cells;
  occupied.assign(static_cast<std::size_t>(n * n), 0);
  const double c = static_cast<double>(n - 1) / 2.0, res = view.resolution_m;
  const double cy = std::cos(view.yaw_rad), sy = std::sin(view.yaw_rad);
  // The moving objects at the stamp (interpolated; an object is absent beyond 60 ms of its track).
  struct Oriented {
    double x, y, c, s, hl, hw;
  };
  std::vector<Oriented> boxes;
  for (const auto& [instance, track] : tracks_) {
    const auto it = std::lower_bound(track.begin(), track.end(), view.stamp_us,
                                     [](const GroundTruthObject& o, std::int64_t t) { return o.stamp_us < t; });
    GroundTruthObject o;
    if (it == track.end()) {
      if (view.stamp_us - track.back().stamp_us > 60000) continue;
      o = track.back();
    } else if (it == track.begin()) {
      if (it->stamp_us - view.stamp_us > 60000) continue;
      o = *it;
    } else {
      const GroundTruthObject& a = *(it - 1);
      const GroundTruthObject& b = *it;
      const double w = static_cast<double>(view.stamp_us - a.stamp_us) / static_cast<double>(b.stamp_us - a.stamp_us);
      o = a;
      o.x_m = a.x_m + w * (b.x_m - a.x_m);
      o.y_m = a.y_m + w * (b.y_m - a.y_m);
      o.yaw_rad = a.yaw_rad + w * std::remainder(b.yaw_rad - a.yaw_rad, 2 * M_PI);
    }
    boxes.push_back(Oriented{o.x_m, o.y_m, std::cos(o.yaw_rad), std::sin(o.yaw_rad), o.length_m / 2, o.width_m / 2});
  }
  for (std::int64_t r = 0; r < n; ++r) {
    const double fwd = (c - static_cast<double>(r)) * res;
    for (std::int64_t col = 0; col < n; ++col) {
      const double left = (c - static_cast<double>(col)) * res;
      const double x = view.reference_x_m + cy * fwd - sy * left;
      const double y = view.reference_y_m + sy * fwd + cy * left;
      bool occ = raster_.OccupiedAt(x, y);
      for (std::size_t k = 0; !occ && k < boxes.size(); ++k) {
        const Oriented& b = boxes[k];
        const double u = b.c * (x - b.x) + b.s * (y - b.y), v = -b.s * (x - b.x) + b.c * (y - b.y);
        occ = std::abs(u) <= b.hl && std::abs(v) <= b.hw;
      }
      occupied[static_cast<std::size_t>(r * n + col)] = occ ? 1 : 0;
    }
  }
}

}  // namespace parmg
