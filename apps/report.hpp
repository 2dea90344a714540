// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "parmg/core/radar_filter.hpp"
#include "parmg/io/radar_pcd.hpp"

namespace parmg::cli {

/// JSON number of a float at its shortest round-trip decimal (4.9f prints as 4.9, not 4.900000095).
nlohmann::ordered_json FloatJson(float value);

/// The `parmg inspect --json` document of one radar PCD (schema in docs/inspect-json.md).
nlohmann::ordered_json InspectJson(const std::filesystem::path& path, const RadarPcd& pcd, const RadarFilter& filter);

/// The same facts as InspectJson, as text for a person.
std::string InspectText(const nlohmann::ordered_json& report);

/// The filter configuration as JSON, as the reports record it.
nlohmann::ordered_json FilterJson(const RadarFilterConfig& config);

}  // namespace parmg::cli
