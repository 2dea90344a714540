// SPDX-License-Identifier: BSD-3-Clause
// The scenes a run maps: a nuScenes scene's sweeps or a sequence directory's scans, as cycles.
#include <map>
#include <string>
#include <utility>

#include "parmg/core/error.hpp"
#include "parmg/io/sequence_dir.hpp"
#include "parmg/pipeline/scene_run.hpp"

namespace parmg::pipeline {

namespace fs = std::filesystem;

namespace {

// A scene's name becomes its output folder's: one plain path component, not hidden (the staging
// folders are) and no "." or "..". 'where' names the file it came from.
void CheckSceneName(const std::string& name, const std::string& where) {
  const bool bad = name.empty() || name == "." || name == ".." || name.front() == '.' ||
                   name.find('/') != std::string::npos || name.find('\0') != std::string::npos;
  if (bad) {
    throw InputError(where + ": scene name '" + name +
                     "' cannot name an output folder (one path component, not starting with '.')");
  }
}

}  // namespace

SceneInput FromNuScenes(const NuScenesDataset& data, const std::string& name) {
  const NuScenesScene scene = data.Scene(name);
  CheckSceneName(name, data.TableFiles().front().string());  // scene.json
  SceneInput in;
  in.name = name;
  in.format = "nuscenes";
  in.key_frames = true;
  in.root = data.Dataroot();
  in.sources = data.TableFiles();
  std::map<std::string, Eigen::Isometry3d> mounts;
  for (const NuScenesSweep& s : scene.sweeps) {
    in.sources.push_back(s.file);
    const auto [it, first] = mounts.emplace(s.channel, s.ego_from_sensor);
    if (!first && !it->second.isApprox(s.ego_from_sensor, 1e-9)) {
      throw InputError("scene " + name + ": calibration of " + s.channel + " changes within the scene (sample_data '" +
                       s.token + "')");
    }
    Cycle c;
    c.sensor = s.channel;
    c.stamp_us = s.stamp_us;
    c.world_from_ego = s.world_from_ego;
    c.key_frame = s.key_frame;
    c.pcd = s.file;
    in.cycles.push_back(std::move(c));
  }
  for (const auto& [channel, pose] : mounts) {
    SensorMount m;
    m.name = channel;
    m.ego_from_sensor = pose;
    in.mounts.push_back(m);
  }
  if (in.cycles.empty()) throw InputError("scene " + name + ": no radar sweeps");
  return in;
}

SceneInput FromSequence(const fs::path& dir) {
  Sequence seq = LoadSequenceDir(dir);
  CheckSceneName(seq.name, (dir / "sequence.yaml").string() + ": name");
  SceneInput in;
  in.name = seq.name;
  in.format = "sequence";
  in.root = dir;
  in.sources = {dir / "sequence.yaml", dir / "ego_poses.csv", dir / "detections.csv"};
  for (const SequenceSensor& s : seq.sensors) {
    SensorMount m;
    m.name = s.name;
    m.ego_from_sensor = s.ego_from_sensor;
    in.mounts.push_back(m);
    if (!s.model.empty()) in.models[s.name] = s.model;
  }
  for (SequenceScan& scan : seq.scans) {
    Cycle c;
    c.sensor = scan.scan.sensor;
    c.stamp_us = scan.scan.stamp_us;
    c.world_from_ego = scan.world_from_ego;
    c.detections = std::move(scan.scan.detections);
    in.cycles.push_back(std::move(c));
  }
  if (in.cycles.empty()) throw InputError(dir.string() + ": detections.csv holds no detection");
  return in;
}

}  // namespace parmg::pipeline
