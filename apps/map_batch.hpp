// SPDX-License-Identifier: BSD-3-Clause
// `parmg map` over many machines, with the schedulers they already have (docs/map-outputs.md,
// "Many machines"): `--shard K/N` picks a deterministic share of the scenes, a failed scene leaves
// a record beside its folder that any machine can read, and `--status` lists what an output folder
// holds for every scene of the input. Nothing here talks to another machine: the shared output
// folder is the only meeting point.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "parmg/io/config_file.hpp"
#include "parmg/io/nuscenes_dataset.hpp"
#include "parmg/pipeline/scene_run.hpp"
#include "parmg/pipeline/scene_sources.hpp"

namespace parmg::cli {

/// `--shard K/N`: this run takes the scenes whose index in the sorted list of scene names is K
/// modulo N. Without the option: 0/1, every scene.
struct Shard {
  std::size_t index = 0;
  std::size_t count = 1;
  [[nodiscard]] bool all() const { return count == 1; }
  /// "K/N", as the option takes it.
  [[nodiscard]] std::string Text() const;
};

/// The largest N `--shard K/N` takes.
constexpr std::size_t kMaxShards = 1000000;

/// Parses `--shard`'s value: two decimal numbers K/N, 0 <= K < N <= kMaxShards. InputError
/// `--shard VALUE: <what is wrong>` otherwise.
Shard ParseShard(const std::string& value);

using pipeline::SceneJob;

/// The jobs the shard takes: each name once (its first job), the names sorted by byte value, the
/// i-th taken when i % N == K. Depends only on the set of names, never on their order.
std::vector<SceneJob> ShardOf(const std::vector<SceneJob>& jobs, const Shard& shard);

/// `OUT/<scene>.failed.json`: the record of a scene's last failed run (schema parmg.map-failure/1).
std::filesystem::path FailureRecordPath(const std::filesystem::path& out, const std::string& scene);

/// Writes the failure record atomically: the scene, the error, when, on which host and process,
/// parmg's version, the shard, the input and the fingerprint digest ("" when not computed).
/// InputError naming the file if it cannot be written.
void WriteFailureRecord(const std::filesystem::path& out, const std::string& scene, const std::string& error,
                        const Shard& shard, const std::string& input, const std::string& digest);

/// Removes the scene's failure record, if any (a scene done or mapped since).
void RemoveFailureRecord(const std::filesystem::path& out, const std::string& scene);

/// The marker a scene's staging folder holds while it is mapped, saying which host and process
/// map it (`.parmg-run.json`; removed before the folder is published).
std::filesystem::path RunMarkerPath(const std::filesystem::path& staging);
void WriteRunMarker(const std::filesystem::path& staging, const Shard& shard);

/// What `parmg map --status` looks at, as `parmg map` would run.
struct StatusRequest {
  std::filesystem::path input;
  std::filesystem::path out;
  const ConfigFile* config = nullptr;
  pipeline::SceneRunOptions run;
  Shard shard;
  bool json = false;
  /// The input's scenes and the reference the run scores them against (a LiDAR's sweeps and a
  /// spinning radar's scans are part of each scene's fingerprint).
  const pipeline::SceneSources* sources = nullptr;
};

/// Prints every scene of 'jobs' (already the shard's) with its state: done, outdated, failed,
/// running or missing, as a table or as JSON (schema parmg.map-status/1). Reads only: maps and
/// writes nothing. Returns 0 when every scene is done, app::kExitNotAllDone otherwise.
int PrintStatus(const StatusRequest& request, const std::vector<SceneJob>& jobs);

}  // namespace parmg::cli
