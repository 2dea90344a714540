// SPDX-License-Identifier: BSD-3-Clause
#include "report.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <string_view>
#include <utility>

#include <fmt/format.h>

namespace parmg::cli {
namespace {

using Json = nlohmann::ordered_json;

// The 18 radar fields of a detection as (name, value) in file order, values as double.
std::array<std::pair<const char*, double>, 18> FieldValues(const RadarDetection& d) {
  return {{{"x", d.x_m},
           {"y", d.y_m},
           {"z", d.z_m},
           {"dyn_prop", d.dyn_prop},
           {"id", d.id},
           {"rcs", d.rcs_dbsm},
           {"vx", d.vx_mps},
           {"vy", d.vy_mps},
           {"vx_comp", d.vx_comp_mps},
           {"vy_comp", d.vy_comp_mps},
           {"is_quality_valid", d.is_quality_valid},
           {"ambig_state", d.ambig_state},
           {"x_rms", d.x_rms},
           {"y_rms", d.y_rms},
           {"invalid_state", d.invalid_state},
           {"pdh0", d.pdh0},
           {"vx_rms", d.vx_rms},
           {"vy_rms", d.vy_rms}}};
}

// Float fields print as their shortest decimal, integer fields as integers.
Json FieldJson(const char* name, double value) {
  static const std::array<std::string_view, 8> kFloatFields = {"x", "y", "z", "rcs", "vx", "vy", "vx_comp", "vy_comp"};
  const bool is_float = std::find(kFloatFields.begin(), kFloatFields.end(), name) != kFloatFields.end();
  if (is_float) return FloatJson(static_cast<float>(value));
  return Json(static_cast<long long>(value));
}

Json IntList(const std::vector<int>& values) {
  Json out = Json::array();
  for (const int v : values) out.push_back(v);
  return out;
}

std::string Num(const Json& v) {
  if (v.is_null()) return "-";
  return v.dump();
}

}  // namespace

Json FloatJson(float value) {
  if (!std::isfinite(value)) return Json(nullptr);
  return Json(std::stod(fmt::format("{}", value)));
}

Json FilterJson(const RadarFilterConfig& config) {
  Json out;
  out["quality_filters_enabled"] = config.quality_filters_enabled;
  out["invalid_states"] = IntList(config.invalid_states);
  out["dyn_props"] = IntList(config.dyn_props);
  out["ambig_states"] = IntList(config.ambig_states);
  out["max_pdh0"] = config.max_pdh0;
  out["max_range_m"] = config.max_range_m;
  return out;
}

Json InspectJson(const std::filesystem::path& path, const RadarPcd& pcd, const RadarFilter& filter) {
  Json report;
  report["schema"] = "parmg.inspect/1";
  report["file"] = path.string();
  report["file_bytes"] = pcd.file_bytes;
  if (const auto name = ParseNuScenesFileName(path.filename().string())) {
    report["nuscenes"] = {{"log", name->log}, {"channel", name->channel}, {"timestamp_us", name->stamp_us}};
  } else {
    report["nuscenes"] = nullptr;
  }

  const PcdHeader& h = pcd.header;
  Json fields = Json::array();
  for (const PcdField& f : h.fields) {
    fields.push_back({{"name", f.name}, {"size", f.size_bytes}, {"type", std::string(1, f.type)}, {"count", f.count}});
  }
  Json viewpoint = Json::array();
  for (const double v : h.viewpoint) viewpoint.push_back(v);
  report["header"] = {{"version", h.version},
                      {"fields", fields},
                      {"width", h.width},
                      {"height", h.height},
                      {"viewpoint", viewpoint},
                      {"points", h.points},
                      {"data", h.data},
                      {"header_bytes", h.header_bytes},
                      {"point_step_bytes", h.point_step_bytes}};
  report["trailing_bytes"] = pcd.trailing_bytes;
  report["trailing_bytes_all_zero"] = pcd.trailing_bytes_all_zero;
  report["empty_by_nan_marker"] = pcd.empty_by_nan_marker;
  report["points"] = pcd.detections.size();

  std::size_t kept_quality = 0;
  for (const RadarDetection& d : pcd.detections) {
    if (filter.ClassifyQuality(d) == RadarRejectReason::kKept) ++kept_quality;
  }
  std::vector<RadarDetection> kept;
  const RadarFilterStats stats = filter.Apply(pcd.detections, kept);
  report["filter"] = FilterJson(filter.config());
  report["kept_by_quality_filters"] = kept_quality;
  report["kept_by_quality_filters_and_range"] = stats.kept;
  report["rejected"] = {{"non_finite", stats.non_finite},
                        {"invalid_state", stats.invalid_state},
                        {"dyn_prop", stats.dyn_prop},
                        {"ambig_state", stats.ambig_state},
                        {"pdh0", stats.pdh0},
                        {"out_of_range", stats.out_of_range}};

  Json ranges = Json::array();
  for (std::size_t k = 0; k < 18; ++k) {
    double lo = INFINITY, hi = -INFINITY;
    const char* name = nullptr;
    for (const RadarDetection& d : pcd.detections) {
      const auto values = FieldValues(d);
      name = values[k].first;
      if (std::isnan(values[k].second)) continue;
      lo = std::min(lo, values[k].second);
      hi = std::max(hi, values[k].second);
    }
    if (name == nullptr) name = FieldValues(RadarDetection{})[k].first;
    const bool any = lo <= hi;
    ranges.push_back({{"name", name},
                      {"min", any ? FieldJson(name, lo) : Json(nullptr)},
                      {"max", any ? FieldJson(name, hi) : Json(nullptr)}});
  }
  report["field_ranges"] = ranges;

  if (pcd.detections.empty()) {
    report["first_point"] = nullptr;
  } else {
    Json first;
    for (const auto& [name, value] : FieldValues(pcd.detections.front())) first[name] = FieldJson(name, value);
    report["first_point"] = first;
  }
  return report;
}

std::string InspectText(const Json& r) {
  std::string out;
  out +=
      fmt::format("file         {} ({} bytes)\n", r["file"].get<std::string>(), r["file_bytes"].get<std::uint64_t>());
  if (!r["nuscenes"].is_null()) {
    out += fmt::format("nuScenes     log {}, channel {}, timestamp {} us\n", r["nuscenes"]["log"].get<std::string>(),
                       r["nuscenes"]["channel"].get<std::string>(), r["nuscenes"]["timestamp_us"].get<std::int64_t>());
  }
  const Json& h = r["header"];
  out += fmt::format(
      "header       PCD {}, DATA {}, POINTS {} (WIDTH {} x HEIGHT {}), {} fields, {}-byte records, "
      "{}-byte header\n",
      h["version"].get<std::string>(), h["data"].get<std::string>(), h["points"].get<std::uint64_t>(),
      h["width"].get<std::uint64_t>(), h["height"].get<std::uint64_t>(), h["fields"].size(),
      h["point_step_bytes"].get<std::uint64_t>(), h["header_bytes"].get<std::uint64_t>());
  std::string names;
  for (const Json& f : h["fields"]) {
    names += fmt::format(" {}:{}{}", f["name"].get<std::string>(), f["type"].get<std::string>(), f["size"].get<int>());
    if (f["count"].get<int>() != 1) names += fmt::format("x{}", f["count"].get<int>());
  }
  out += "fields      " + names + "\n";
  out += fmt::format("padding      {} bytes after the point block{}\n", r["trailing_bytes"].get<std::uint64_t>(),
                     r["trailing_bytes_all_zero"].get<bool>() ? ", all zero" : ", NOT all zero");
  out += fmt::format("points       {}{}\n", r["points"].get<std::size_t>(),
                     r["empty_by_nan_marker"].get<bool>() ? " (empty cloud: NaN in the first point)" : "");
  const Json& f = r["filter"];
  out += fmt::format("kept         {} by the quality filters{}; {} of them within {:g} m\n",
                     r["kept_by_quality_filters"].get<std::size_t>(),
                     f["quality_filters_enabled"].get<bool>() ? "" : " (disabled)",
                     r["kept_by_quality_filters_and_range"].get<std::size_t>(), f["max_range_m"].get<double>());
  std::string rejected;
  for (const auto& [reason, count] : r["rejected"].items())
    rejected += fmt::format(" {} {},", reason, count.get<std::size_t>());
  if (!rejected.empty()) rejected.pop_back();
  out += "rejected    " + rejected + "\n";
  out += fmt::format("{:<18}{:>14}{:>14}{:>16}\n", "field", "min", "max", "first point");
  for (const Json& range : r["field_ranges"]) {
    const std::string name = range["name"].get<std::string>();
    const Json first = r["first_point"].is_null() ? Json(nullptr) : r["first_point"][name];
    out += fmt::format("  {:<16}{:>14}{:>14}{:>16}\n", name, Num(range["min"]), Num(range["max"]), Num(first));
  }
  return out;
}

}  // namespace parmg::cli
