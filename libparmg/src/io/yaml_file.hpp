// SPDX-License-Identifier: BSD-3-Clause
// Internal to parmg_io: loading a YAML file with errors that name it, and a value as errors show it.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "parmg/core/error.hpp"

namespace parmg {

/// The most values a YAML document of ours may hold with its aliases expanded: a config or a
/// sequence.yaml has a few hundred, while ten lines of anchors, each listing the one before ten
/// times, expand to 10^10 (a 700-byte params block took the reader minutes and gigabytes).
inline constexpr std::size_t kMaxYamlValues = 100000;

/// Whether 'node' holds more than kMaxYamlValues values (keys, values, items) once its aliases are
/// expanded; it stops counting there.
inline bool TooManyYamlValues(const YAML::Node& node) {
  std::size_t count = 0;
  std::vector<YAML::Node> stack{node};
  while (!stack.empty()) {
    if (++count > kMaxYamlValues) return true;
    const YAML::Node n = stack.back();
    stack.pop_back();
    if (n.IsSequence()) {
      for (const YAML::Node& item : n) stack.push_back(item);
    } else if (n.IsMap()) {
      for (const auto& kv : n) {
        stack.push_back(kv.first);
        stack.push_back(kv.second);
      }
    }
  }
  return false;
}

/// Parses 'path'; InputError "<path>: <missing>" if it is not a file, "<path>: not valid YAML: …"
/// if it does not parse, and if its aliases expand to more than kMaxYamlValues values.
inline YAML::Node LoadYamlFile(const std::filesystem::path& path, const std::string& missing) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError(path.string() + ": " + missing);
  YAML::Node root;
  try {
    root = YAML::LoadFile(path.string());
  } catch (const YAML::Exception& e) {
    throw InputError(path.string() + ": not valid YAML: " + e.what());
  }
  if (TooManyYamlValues(root)) {
    throw InputError(path.string() + ": more than " + std::to_string(kMaxYamlValues) +
                     " values once its aliases are expanded (an alias bomb?)");
  }
  return root;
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

/// True when 'text' is UTF-8: no stray or missing continuation bytes, no overlong forms, no
/// surrogates, nothing above U+10FFFF.
inline bool IsUtf8(std::string_view text) {
  std::size_t i = 0;
  while (i < text.size()) {
    const auto lead = static_cast<unsigned char>(text[i]);
    std::size_t length = 0;
    char32_t code = 0, least = 0;
    if (lead < 0x80) {
      ++i;
      continue;
    } else if (lead >= 0xc2 && lead <= 0xdf) {
      length = 2, code = lead & 0x1fU, least = 0x80;
    } else if (lead >= 0xe0 && lead <= 0xef) {
      length = 3, code = lead & 0x0fU, least = 0x800;
    } else if (lead >= 0xf0 && lead <= 0xf4) {
      length = 4, code = lead & 0x07U, least = 0x10000;
    } else {
      return false;
    }
    if (text.size() - i < length) return false;
    for (std::size_t k = 1; k < length; ++k) {
      const auto c = static_cast<unsigned char>(text[i + k]);
      if ((c & 0xc0U) != 0x80) return false;
      code = (code << 6) | (c & 0x3fU);
    }
    if (code < least || code > 0x10ffff || (code >= 0xd800 && code <= 0xdfff)) return false;
    i += length;
  }
  return true;
}

/// A YAML value used as text (a name, a key, a string value): its scalar ("null" for an empty
/// value, as yaml-cpp has it). InputError saying what is wrong (the caller says where) for a list
/// or a map, and for text that is not UTF-8: YAML's encoding, and summary.json, which echoes
/// names and values, must be UTF-8 to be JSON.
inline std::string YamlString(const YAML::Node& node) {
  if (!node.IsScalar() && !node.IsNull()) throw InputError("must be text, got " + YamlText(node));
  std::string text = node.as<std::string>();
  if (!IsUtf8(text)) throw InputError("is not UTF-8 text");
  return text;
}

}  // namespace parmg
