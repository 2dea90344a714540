// SPDX-License-Identifier: BSD-3-Clause
// What made a scene's outputs (docs/map-outputs.md, "Fingerprint"): parmg's version, the
// effective configuration, the run options that change outputs, and the identity of every file
// read (the input's files and the sensor-model plugins, by size and modification time). A rerun
// of `parmg map` skips a scene only when the fingerprint in its summary.json matches.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "parmg/pipeline/scene_run.hpp"

namespace parmg::pipeline {

/// parmg's version (the project version CMake sets).
const char* ParmgVersion();

/// The identity of a set of files: how many, their bytes, and the MD5 of one line per file
/// (`path <TAB> size <TAB> mtime in ns`, in the order given).
struct FilesIdentity {
  std::size_t files = 0;
  std::uintmax_t bytes = 0;
  std::string md5;
};

struct Fingerprint {
  std::string parmg_version;
  std::string config_md5;          ///< of the effective configuration (summary.json's "config", compact JSON)
  nlohmann::ordered_json options;  ///< the run options that change outputs
  FilesIdentity input;             ///< SceneInput::sources (named relative to its root) and the ground truth's files
  FilesIdentity models;            ///< the plugin libraries of the scene's sensor models (absolute paths)
  std::string digest;              ///< MD5 of all of the above: equal digests, equal outputs
};

/// The fingerprint of mapping 'in' with 'config' and 'options' (and the ground truth of 'extras',
/// when it scores). InputError naming a file that cannot be read.
Fingerprint SceneFingerprint(const SceneInput& in, const ConfigFile& config, const SceneRunOptions& options,
                             const SceneExtras& extras);

/// The fingerprint as summary.json holds it ("fingerprint").
nlohmann::ordered_json FingerprintJson(const Fingerprint& fingerprint);

/// Why the outputs a summary.json describes were not made by 'now' ("" when they were): no
/// summary, an incomplete or unreadable one, or which part of the fingerprint differs (with the
/// configuration keys that changed). Reads 'summary_path'.
std::string WhyOutdated(const std::filesystem::path& summary_path, const Fingerprint& now, const ConfigFile& config);

}  // namespace parmg::pipeline
