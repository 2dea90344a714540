// SPDX-License-Identifier: BSD-3-Clause
// `parmg simulate`'s dataset: the options checked, the folders made, the tables every scene shares
// (category, attribute, visibility, sensor), the scenes (simulate_scene.cpp), then every table.
#include "parmg/sim/simulate.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "parmg/core/error.hpp"
#include "parmg/io/map_writers.hpp"
#include "simulate_tables.hpp"

namespace parmg::sim {
namespace detail {

std::uint64_t SplitMix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

// A nuScenes-style 32-hex-digit token, a pure function of its parts.
std::string Token(std::uint64_t seed, const std::string& parts) {
  std::uint64_t h = 1469598103934665603ULL ^ seed;
  for (const char c : parts) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ULL;
  return fmt::format("{:016x}{:016x}", SplitMix(h), SplitMix(h ^ 0x5bd1e995ULL));
}

Eigen::Isometry3d Mount(double x, double y, double z, double yaw_deg) {
  Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
  m.translation() = Eigen::Vector3d(x, y, z);
  m.linear() = Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return m;
}

}  // namespace detail

namespace {

namespace fs = std::filesystem;
using detail::Json;
using detail::Mount;
using detail::SimulateScene;
using detail::Tables;
using detail::Token;

void WriteJsonTable(const fs::path& path, const Json& rows) {
  WriteFileAtomically(path, [&](std::ostream& out) { out << rows.dump(1) << "\n"; });
}

}  // namespace

std::vector<SimRadar> NuScenesRadars() {
  return {{"RADAR_FRONT", Mount(3.412, 0.0, 0.5, 0.0)},
          {"RADAR_FRONT_LEFT", Mount(2.422, 0.800, 0.78, 88.0)},
          {"RADAR_FRONT_RIGHT", Mount(2.422, -0.800, 0.77, -91.0)},
          {"RADAR_BACK_LEFT", Mount(-0.562, 0.628, 0.53, 174.0)},
          {"RADAR_BACK_RIGHT", Mount(-0.562, -0.618, 0.53, -176.0)}};
}

std::vector<SimulatedScene> SimulateDataset(const SimulateOptions& opt,
                                            const std::function<void(const SimulatedScene&)>& progress) {
  if (opt.scenes < 1 || opt.scenes > 1000)
    throw InputError(fmt::format("--scenes {}: must be between 1 and 1000", opt.scenes));
  // At least one key frame (2 Hz) with a sweep of every radar (13 Hz) and a fused frame.
  if (!(opt.duration_s >= 1.0) || !(opt.duration_s <= 3600.0))
    throw InputError(fmt::format("--duration {}: must be a number of seconds in [1, 3600]", opt.duration_s));
  if (!(opt.ground_truth_resolution_m > 0.0)) throw InputError("ground truth resolution must be > 0");
  std::error_code ec;
  const fs::path table_dir = opt.out / opt.version;
  if (fs::exists(table_dir / "scene.json", ec) && !opt.force)
    throw InputError(opt.out.string() + ": already holds a dataset (" + (table_dir / "scene.json").string() +
                     "); choose another --out or pass --force to overwrite it");
  if (fs::exists(opt.out, ec) && !fs::is_directory(opt.out, ec))
    throw InputError(opt.out.string() + ": exists and is not a folder");
  std::vector<SimRadar> radars = opt.radars.empty() ? NuScenesRadars() : opt.radars;
  std::vector<std::string> channels;
  for (const SimRadar& r : radars) {
    if (r.channel.rfind("RADAR_", 0) != 0 || r.channel.find('/') != std::string::npos)
      throw InputError("sensor '" + r.channel + "': a simulated radar needs a nuScenes channel name (RADAR_…)");
    if (std::count(channels.begin(), channels.end(), r.channel) > 0)
      throw InputError("sensor '" + r.channel + "' is listed twice");
    channels.push_back(r.channel);
  }
  if (opt.lidar) channels.push_back("LIDAR_TOP");
  for (const std::string& folder : {std::string("samples"), std::string("sweeps")}) {
    for (const std::string& c : channels) {
      fs::create_directories(opt.out / folder / c, ec);
      if (ec) throw InputError((opt.out / folder / c).string() + ": cannot create: " + ec.message());
    }
  }
  fs::create_directories(table_dir, ec);
  if (ec) throw InputError(table_dir.string() + ": cannot create: " + ec.message());

  Tables tables;
  auto add_category = [&](const std::string& name, const std::string& description, int index) {
    tables.category_token[name] = Token(0, "category/" + name);
    tables.category.push_back(
        {{"token", tables.category_token[name]}, {"name", name}, {"description", description}, {"index", index}});
  };
  add_category("vehicle.car", "Vehicle designed primarily for personal use.", 17);
  add_category("human.pedestrian.adult", "Adult subcategory.", 2);
  for (const char* name :
       {"vehicle.moving", "vehicle.stopped", "vehicle.parked", "pedestrian.moving", "pedestrian.standing"}) {
    tables.attribute_token[name] = Token(0, std::string("attribute/") + name);
    tables.attribute.push_back({{"token", tables.attribute_token[name]}, {"name", name}, {"description", name}});
  }
  const char* levels[] = {"v0-40", "v40-60", "v60-80", "v80-100"};
  for (int v = 0; v < 4; ++v)
    tables.visibility.push_back({{"description", fmt::format("visibility of whole object is {}", levels[v])},
                                 {"token", std::to_string(v + 1)},
                                 {"level", levels[v]}});
  for (const std::string& c : channels) {
    tables.sensor_token[c] = Token(0, "sensor/" + c);
    tables.sensor.push_back(
        {{"token", tables.sensor_token[c]}, {"channel", c}, {"modality", c == "LIDAR_TOP" ? "lidar" : "radar"}});
  }
  SimulateOptions options = opt;
  options.radars = radars;
  std::vector<SimulatedScene> scenes;
  for (int k = 0; k < opt.scenes; ++k) {
    scenes.push_back(SimulateScene(options, k, tables));
    if (progress) progress(scenes.back());
  }
  // Tables last: a dataset whose tables exist is complete.
  const std::pair<const char*, const Json*> files[] = {
      {"category", &tables.category},
      {"attribute", &tables.attribute},
      {"visibility", &tables.visibility},
      {"instance", &tables.instance},
      {"sensor", &tables.sensor},
      {"calibrated_sensor", &tables.calibrated_sensor},
      {"ego_pose", &tables.ego_pose},
      {"log", &tables.log},
      {"sample", &tables.sample},
      {"sample_data", &tables.sample_data},
      {"sample_annotation", &tables.sample_annotation},
      {"map", &tables.map},
      {"scene", &tables.scene}};  // scene.json last: its presence marks a complete dataset
  for (const auto& [name, rows] : files) WriteJsonTable(table_dir / (std::string(name) + ".json"), *rows);
  return scenes;
}

}  // namespace parmg::sim
