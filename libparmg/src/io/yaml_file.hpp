// SPDX-License-Identifier: BSD-3-Clause
// Internal to parmg_io: loading a YAML file with errors that name it, and a value as errors show it.
#pragma once

#include <filesystem>
#include <string>
#include <system_error>

#include <yaml-cpp/yaml.h>

#include "parmg/core/error.hpp"

namespace parmg {

/// Parses 'path'; InputError "<path>: <missing>" if it is not a file, "<path>: not valid YAML: …"
/// if it does not parse.
inline YAML::Node LoadYamlFile(const std::filesystem::path& path, const std::string& missing) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError(path.string() + ": " + missing);
  try {
    return YAML::LoadFile(path.string());
  } catch (const YAML::Exception& e) {
    throw InputError(path.string() + ": not valid YAML: " + e.what());
  }
}

/// A value as it was written, for error messages: scalars verbatim, lists and maps in flow style.
inline std::string YamlText(const YAML::Node& node) {
  if (node.IsScalar()) return node.Scalar();
  if (node.IsNull()) return "nothing";
  YAML::Emitter e;
  e.SetSeqFormat(YAML::Flow);
  e.SetMapFormat(YAML::Flow);
  e << node;
  return e.c_str();
}

}  // namespace parmg
