// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <type_traits>
#include <variant>

#include "parmg/core/radar_scan.hpp"

namespace parmg {

/// The RadarDetection member a radar PCD field is stored in.
using RadarMember =
    std::variant<float RadarDetection::*, std::int8_t RadarDetection::*, std::int16_t RadarDetection::*>;

/// One field of the nuScenes radar PCD record, exactly as the real files declare it.
struct RadarPcdFieldSpec {
  std::string_view name;
  int size_bytes;  ///< PCD SIZE.
  char type;       ///< PCD TYPE ('F' or 'I').
  int count;       ///< PCD COUNT.
  RadarMember member;
  /// A NaN here in the first point is the devkit's empty-cloud marker (any NaN in the first
  /// point means "no detections"), and the writer's empty cycle puts a NaN here.
  bool nan_marker;
};

/// The nuScenes radar record in file order: the one table that the header check, the binary
/// decoder, the writer and the empty-cloud marker all use. Packed, no padding: 43 bytes.
inline constexpr std::array<RadarPcdFieldSpec, 18> kNuScenesRadarFields = {{
    {"x", 4, 'F', 1, &RadarDetection::x_m, true},
    {"y", 4, 'F', 1, &RadarDetection::y_m, true},
    {"z", 4, 'F', 1, &RadarDetection::z_m, true},
    {"dyn_prop", 1, 'I', 1, &RadarDetection::dyn_prop, false},
    {"id", 2, 'I', 1, &RadarDetection::id, false},
    {"rcs", 4, 'F', 1, &RadarDetection::rcs_dbsm, true},
    {"vx", 4, 'F', 1, &RadarDetection::vx_mps, true},
    {"vy", 4, 'F', 1, &RadarDetection::vy_mps, true},
    {"vx_comp", 4, 'F', 1, &RadarDetection::vx_comp_mps, true},
    {"vy_comp", 4, 'F', 1, &RadarDetection::vy_comp_mps, true},
    {"is_quality_valid", 1, 'I', 1, &RadarDetection::is_quality_valid, false},
    {"ambig_state", 1, 'I', 1, &RadarDetection::ambig_state, false},
    {"x_rms", 1, 'I', 1, &RadarDetection::x_rms, false},
    {"y_rms", 1, 'I', 1, &RadarDetection::y_rms, false},
    {"invalid_state", 1, 'I', 1, &RadarDetection::invalid_state, false},
    {"pdh0", 1, 'I', 1, &RadarDetection::pdh0, false},
    {"vx_rms", 1, 'I', 1, &RadarDetection::vx_rms, false},
    {"vy_rms", 1, 'I', 1, &RadarDetection::vy_rms, false},
}};

namespace radar_pcd_detail {

constexpr std::array<std::size_t, kNuScenesRadarFields.size() + 1> RecordOffsets() {
  std::array<std::size_t, kNuScenesRadarFields.size() + 1> out{};
  for (std::size_t k = 0; k < kNuScenesRadarFields.size(); ++k) {
    const RadarPcdFieldSpec& f = kNuScenesRadarFields[k];
    out[k + 1] = out[k] + static_cast<std::size_t>(f.size_bytes) * static_cast<std::size_t>(f.count);
  }
  return out;
}

// The decoder and the writer memcpy each field straight into its member, so the member's C++ type
// must be exactly the file's SIZE and TYPE; only float fields can carry the NaN marker.
constexpr bool TableMatchesRadarDetection() {
  for (const RadarPcdFieldSpec& f : kNuScenesRadarFields) {
    const bool same = std::visit(
        [&f](auto member) {
          using T = std::remove_reference_t<decltype(std::declval<RadarDetection&>().*member)>;
          const char type = std::is_floating_point_v<T> ? 'F' : std::is_signed_v<T> ? 'I' : 'U';
          return sizeof(T) == static_cast<std::size_t>(f.size_bytes) && type == f.type;
        },
        f.member);
    if (!same || f.count != 1 || (f.nan_marker && f.type != 'F')) return false;
  }
  return true;
}

}  // namespace radar_pcd_detail

/// Byte offset of each field in the record; the last entry is the record size.
inline constexpr auto kNuScenesRadarOffsets = radar_pcd_detail::RecordOffsets();
inline constexpr std::size_t kNuScenesRadarRecordBytes = kNuScenesRadarOffsets.back();

static_assert(radar_pcd_detail::TableMatchesRadarDetection(), "a radar field's SIZE/TYPE differs from its member");
static_assert(kNuScenesRadarRecordBytes == 43, "the nuScenes radar record is 43 packed bytes");

}  // namespace parmg
