// SPDX-License-Identifier: BSD-3-Clause
// A whole dataroot fused (parmg fuse, docs/lidar.md).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <mutex>
#include <optional>
#include <set>

#include <fmt/format.h>

#include "parmg/core/error.hpp"
#include "parmg/io/derived_root.hpp"
#include "parmg/io/lidar_bev.hpp"
#include "parmg/io/map_writers.hpp"
#include "parmg/lidar/fusion.hpp"
#include "parmg/pipeline/parallel.hpp"

namespace parmg::lidar {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

constexpr const char* kMarker = "parmg_fusion/fusion.json";

const char* SyncName(SyncRule rule) {
  return rule == SyncRule::kCausal ? "causal" : "nearest";
}

Json SceneJson(const SceneFusion& f) {
  double offset_max = 0.0, offset_sum = 0.0, dt_max = 0.0, age_max = 0.0, points = 0.0;
  for (const FrameAlignment& a : f.frames) {
    offset_max = std::max(offset_max, a.nearest_offset_m);
    offset_sum += a.nearest_offset_m;
    dt_max = std::max(dt_max, std::abs(a.nearest_dt_ms));
    if (std::isfinite(a.causal_age_ms)) age_max = std::max(age_max, a.causal_age_ms);
    points += static_cast<double>(a.radar_points);
  }
  const double n = std::max<double>(1.0, static_cast<double>(f.frames.size()));
  const FusionTimings& t = f.timings;
  Json j;
  j["name"] = f.scene;
  j["lidar_sweeps"] = f.frames.size();
  j["radar_scans"] = f.radar_scans;
  j["radar_points_mean"] = points / n;
  j["nearest_dt_ms_max"] = dt_max;
  j["nearest_offset_m_max"] = offset_max;
  j["nearest_offset_m_mean"] = offset_sum / n;
  j["causal_age_ms_max"] = age_max;
  j["alignment_csv"] = "parmg_fusion/" + f.scene + "/alignment.csv";
  // Measured times, under "timings" as summary.json has them (tools/compare-outputs leaves them aside).
  j["timings"] = {{"stages_s",
                   {{"radar_read", t.radar_read},
                    {"integrate", t.integrate},
                    {"map_points", t.map_points},
                    {"intensity", t.intensity},
                    {"transform", t.transform},
                    {"lidar_read", t.lidar_read},
                    {"lidar_write", t.lidar_write},
                    {"other", t.other}}},
                  {"total_s", t.total},
                  {"sweeps_per_s", t.total > 0.0 ? static_cast<double>(f.frames.size()) / t.total : 0.0}};
  return j;
}

// The bird's-eye PNGs of a fused scene's chosen key frames, read back from what was written.
std::vector<fs::path> Pictures(const SceneFusion& f, const std::vector<NuScenesSweep>& sweeps, const fs::path& root,
                               const FuseRootRequest& r) {
  std::vector<fs::path> written;
  if (r.pictures == KeyFramePictures::kNone) return written;
  std::vector<std::size_t> keys;
  for (std::size_t i = 0; i < sweeps.size(); ++i) {
    if (sweeps[i].key_frame) keys.push_back(i);
  }
  if (keys.empty()) return written;
  if (r.pictures == KeyFramePictures::kMiddle) keys = {keys[keys.size() / 2]};
  std::vector<LidarPoint> points;
  for (const std::size_t i : keys) {
    const NuScenesSweep& sweep = sweeps[i];
    ReadLidarPcdBin(root / sweep.filename, points);
    LidarBevStyle style;
    style.caption = fmt::format("{} fused ({} sync, {:.2g} m blocks)", f.scene, SyncName(r.sync),
                                r.points.resolution_m * r.points.downsample);
    const fs::path picture = fs::path("parmg_fusion") / f.scene / (sweep.token + ".png");
    WriteLidarBevPng(root / picture, points, style);
    written.push_back(picture);
  }
  return written;
}

}  // namespace

FuseRootResult FuseDataroot(const FuseRootRequest& r) {
  const auto t0 = std::chrono::steady_clock::now();
  if (r.config == nullptr || !r.config_model) throw std::invalid_argument("FuseDataroot: config and model required");
  ValidateMapPointOptions(r.points);
  {
    MapperConfig mc = r.config->mapper;
    mc.resolution_m = r.points.resolution_m;
    ValidateMapperConfig(mc);  // a grid over the memory limit at this resolution, say
  }
  std::error_code ec;
  if (fs::exists(r.input / kMarker, ec)) {
    throw InputError(r.input.string() + ": is a fused root already (" + kMarker +
                     "): fuse the root it was made from (a foggy root is fine)");
  }
  // The output as a folder name ("fused/" is "fused"): StagedFolder stages beside it.
  fs::path out = fs::absolute(r.out, ec).lexically_normal();
  if (out.filename().empty()) out = out.parent_path();
  const NuScenesDataset data(r.input, r.version);
  std::vector<std::string> names = r.scenes.empty() ? data.SceneNames() : r.scenes;
  {
    std::set<std::string> seen;
    for (const std::string& n : names) {
      if (!seen.insert(n).second) throw InputError("--scene " + n + ": given twice");
    }
  }
  // The scenes' LiDAR sweeps, read before anything is written: unknown scenes and a root
  // without LiDAR fail here.
  std::vector<std::vector<NuScenesSweep>> lidar(names.size());
  std::set<fs::path> rewritten;
  std::size_t with_lidar = 0;
  for (std::size_t i = 0; i < names.size(); ++i) {
    // A missing file fails its scene when it is read, not the whole run.
    lidar[i] = data.Scene(names[i], "LIDAR_TOP", false).sweeps;
    with_lidar += lidar[i].empty() ? 0 : 1;
    for (const NuScenesSweep& s : lidar[i]) {
      // The sweep is written at its table filename under the output: it must name a file inside
      // the dataroot, once (else the output could overwrite or remove a file outside it).
      const fs::path relative = fs::path(s.filename).lexically_normal();
      if (relative.is_absolute() || relative.empty() || *relative.begin() == ".." || !relative.has_filename()) {
        throw InputError(s.file.string() + ": sample_data '" + s.token + "' has a filename outside the dataroot");
      }
      if (!rewritten.insert(relative).second) {
        throw InputError(s.file.string() + ": listed twice in sample_data (a second time by '" + s.token + "')");
      }
    }
  }
  if (with_lidar == 0) {
    throw InputError(
        r.input.string() + ": no LIDAR_TOP sweep in " +
        (names.size() == 1 ? "scene " + names.front() : fmt::format("any of its {} scene(s)", names.size())) +
        ": nothing to fuse the radar maps into");
  }
  CheckDerivedRoot(r.input, out, kMarker);

  FuseRootResult result;
  StagedFolder staged(out);
  const fs::path root = staged.staging();
  try {
    const MirrorStats mirror = MirrorDataroot(
        r.input, root, [&](const fs::path& relative) { return rewritten.count(relative.lexically_normal()) > 0; });
    result.shared_files = mirror.linked + mirror.copied + mirror.symlinks;

    std::vector<std::optional<SceneFusion>> fused(names.size());
    std::vector<std::vector<fs::path>> pictures(names.size());
    std::vector<std::string> errors(names.size());
    std::mutex lines;
    std::atomic<bool> cleanup_failed{false};
    std::string cleanup_error;  // written once, by the thread that set cleanup_failed
    const auto say = [&](const std::string& line) {
      if (!r.on_line) return;
      const std::lock_guard<std::mutex> lock(lines);
      r.on_line(line);
    };
    // Each scene on its own; a failed one is named and cleaned up here, and the others go on.
    pipeline::ParallelFor(names.size(), r.jobs, [&](std::size_t k) {
      try {
        const pipeline::SceneInput in = pipeline::FromNuScenes(data, names[k]);
        FusionRequest q;
        q.radar = &in;
        q.lidar = &lidar[k];
        q.config = r.config;
        q.config_model = r.config_model;
        q.sensor_models = r.sensor_models;
        q.sync = r.sync;
        q.points = r.points;
        q.out_root = root;
        if (r.on_progress)
          q.on_progress = [&, k](std::size_t done, std::size_t total) { r.on_progress(names[k], done, total); };
        SceneFusion f = FuseScene(q);
        const fs::path dir = root / "parmg_fusion" / names[k];
        std::error_code made;  // this thread's
        fs::create_directories(dir, made);
        WriteFileAtomically(dir / "alignment.csv", [&](std::ostream& o) { o << AlignmentCsv(f); });
        pictures[k] = Pictures(f, lidar[k], root, r);
        double dt_max = 0.0, offset_max = 0.0;
        for (const FrameAlignment& a : f.frames) {
          dt_max = std::max(dt_max, std::abs(a.nearest_dt_ms));
          offset_max = std::max(offset_max, a.nearest_offset_m);
        }
        say(fmt::format(
            "scene {}: {} LiDAR sweeps fused with {} radar scans ({} sync), {:.0f} sweeps/s; the "
            "nearest rule would be off by up to {:.0f} ms, {:.2f} m",
            names[k], f.frames.size(), f.radar_scans, SyncName(r.sync),
            f.timings.total > 0 ? static_cast<double>(f.frames.size()) / f.timings.total : 0.0, dt_max, offset_max));
        fused[k] = std::move(f);
      } catch (const std::exception& e) {
        errors[k] = staged.AtFinalPlace(e.what());
        // What it wrote goes (its sweeps, alignment.csv, pictures): a loader must not read half a
        // scene fused. If that fails, nothing is published (below).
        std::error_code rm;
        for (const NuScenesSweep& s : lidar[k]) {
          if (!fs::remove(root / s.filename, rm) && rm && !cleanup_failed.exchange(true)) {
            cleanup_error = (root / s.filename).string() + ": cannot remove a failed scene's sweep: " + rm.message();
          }
        }
        fs::remove_all(root / "parmg_fusion" / names[k], rm);
        say(fmt::format("parmg: error: scene {}: {}", names[k], errors[k]));
      }
    });
    if (cleanup_failed) throw InputError(cleanup_error);

    Json doc;
    doc["schema"] = "parmg.fusion/1";
    doc["input"] = fs::absolute(r.input, ec).lexically_normal().string();
    doc["version"] = r.version;
    doc["sync"] = SyncName(r.sync);
    doc["points"] = {{"resolution_m", r.points.resolution_m},
                     {"downsample", r.points.downsample},
                     {"band", {r.points.band_low, r.points.band_high}},
                     {"keep_empty", r.points.keep_empty},
                     {"intensity", r.points.intensity == IntensityRule::kQuantile ? "quantile" : "median"},
                     {"radar_ring", kRadarRing}};
    doc["config"] = r.config_json;
    doc["shared_files"] = result.shared_files;
    doc["scenes"] = Json::array();
    doc["failed"] = Json::array();
    for (std::size_t k = 0; k < names.size(); ++k) {
      if (fused[k]) {
        doc["scenes"].push_back(SceneJson(*fused[k]));
        doc["scenes"].back()["pictures"] = Json::array();
        for (const fs::path& p : pictures[k]) {
          doc["scenes"].back()["pictures"].push_back(p.string());
          result.pictures.push_back(p);
        }
        result.scenes.push_back(std::move(*fused[k]));
      } else {
        doc["failed"].push_back({{"scene", names[k]}, {"error", errors[k]}});
        result.failed.emplace_back(names[k], errors[k]);
      }
    }
    result.total_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    doc["timings"] = {{"total_s", result.total_s}};
    fs::create_directories(root / "parmg_fusion", ec);
    WriteFileAtomically(root / kMarker, [&](std::ostream& o) { o << doc.dump(2) << "\n"; });
  } catch (const InputError& e) {
    // A message naming a file of the staging folder names it where it would have been.
    throw InputError(staged.AtFinalPlace(e.what()));
  }
  staged.Commit();
  return result;
}

}  // namespace parmg::lidar
