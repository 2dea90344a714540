// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/io/radar_pcd.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <mutex>
#include <system_error>

#include <fmt/format.h>
#include <pcl/PCLPointCloud2.h>
#include <pcl/console/print.h>
#include <pcl/io/pcd_io.h>

#include "parmg/core/error.hpp"
#include "parmg/io/map_writers.hpp"

namespace parmg {
namespace {

namespace fs = std::filesystem;

// A header longer than this is not a PCD header; real radar headers are ~370 bytes.
constexpr std::size_t kMaxHeaderBytes = 64 * 1024;
// nuScenes radar files are padded with zeros to 4096 + point_step · N bytes.
constexpr std::uint64_t kNuScenesPaddingBytes = 4096;

[[noreturn]] void Fail(const fs::path& path, const std::string& what) {
  throw InputError(path.string() + ": " + what);
}

std::vector<std::string_view> Tokens(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

template <typename T>
T ParseNumber(const fs::path& path, std::string_view key, std::string_view token) {
  T value{};
  const char* end = token.data() + token.size();
  const auto [ptr, ec] = std::from_chars(token.data(), end, value);
  if (ec != std::errc() || ptr != end) {
    Fail(path, fmt::format("header {}: '{}' is not a valid number", key, token));
  }
  return value;
}

double ParseDouble(const fs::path& path, std::string_view key, std::string_view token) {
  // std::from_chars for double is in libstdc++ 11+, but strtod keeps us portable to older ones.
  const std::string s(token);
  char* end = nullptr;
  const double value = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || s.empty()) {
    Fail(path, fmt::format("header {}: '{}' is not a valid number", key, token));
  }
  return value;
}

void CheckPathIsReadableFile(const fs::path& path) {
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (ec || !fs::exists(status)) Fail(path, "no such file");
  if (fs::is_directory(status)) Fail(path, "is a directory, not a PCD file");
  if (!fs::is_regular_file(status)) Fail(path, "is not a regular file");
}

std::uint64_t FileBytes(const fs::path& path) {
  std::error_code ec;
  const std::uintmax_t bytes = fs::file_size(path, ec);
  if (ec) Fail(path, "cannot read its size: " + ec.message());
  return bytes;
}

// Reads the bytes [offset, offset + count) of a file.
std::string ReadBytes(const fs::path& path, std::uint64_t offset, std::uint64_t count) {
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail(path, "cannot be opened for reading");
  std::string buffer(count, '\0');
  in.seekg(static_cast<std::streamoff>(offset));
  in.read(buffer.data(), static_cast<std::streamsize>(count));
  buffer.resize(static_cast<std::size_t>(in.gcount()));
  return buffer;
}

// PCL's ascii decoder turns a token that is not a number into 0 without a word, so every line is
// checked here first: one line per point, as many numbers as the fields' COUNTs add up to.
void CheckAsciiBlock(const fs::path& path, const PcdHeader& header) {
  std::uint64_t values_per_point = 0;
  for (const PcdField& f : header.fields) values_per_point += static_cast<std::uint64_t>(f.count);
  std::ifstream in(path, std::ios::binary);
  in.seekg(static_cast<std::streamoff>(header.header_bytes));
  std::string line;
  std::uint64_t point = 0;
  while (point < header.points && std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::vector<std::string_view> tokens = Tokens(line);
    if (tokens.empty()) continue;
    if (tokens.size() != values_per_point) {
      Fail(path, fmt::format("ascii point {} has {} values, expected {}", point, tokens.size(), values_per_point));
    }
    for (const std::string_view token : tokens) {
      const std::string s(token);
      char* end = nullptr;
      errno = 0;
      (void)std::strtod(s.c_str(), &end);
      const bool nan_word = s == "nan" || s == "NaN" || s == "-nan";
      if (!nan_word && end != s.c_str() + s.size()) {
        Fail(path, fmt::format("ascii point {} holds '{}', which is not a number", point, token));
      }
    }
    ++point;
  }
  if (point < header.points) {
    Fail(path, fmt::format("ascii data holds {} points but POINTS says {} (truncated file?)", point, header.points));
  }
}

void SilencePcl() {
  // PCL prints its own complaints to stderr; ours name the file, so keep only those.
  static std::once_flag once;
  std::call_once(once, [] { pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS); });
}

// Reads one element of a PCL field as double; false for a datatype we do not know.
bool LoadAsDouble(const std::uint8_t* p, std::uint8_t datatype, double& out) {
  auto load = [p](auto tag) {
    decltype(tag) v;
    std::memcpy(&v, p, sizeof v);
    return static_cast<double>(v);
  };
  switch (datatype) {
    case pcl::PCLPointField::INT8:
      out = load(std::int8_t{});
      return true;
    case pcl::PCLPointField::UINT8:
      out = load(std::uint8_t{});
      return true;
    case pcl::PCLPointField::INT16:
      out = load(std::int16_t{});
      return true;
    case pcl::PCLPointField::UINT16:
      out = load(std::uint16_t{});
      return true;
    case pcl::PCLPointField::INT32:
      out = load(std::int32_t{});
      return true;
    case pcl::PCLPointField::UINT32:
      out = load(std::uint32_t{});
      return true;
    case pcl::PCLPointField::FLOAT32:
      out = load(float{});
      return true;
    case pcl::PCLPointField::FLOAT64:
      out = load(double{});
      return true;
    default:
      return false;
  }
}

// Where each of the 18 radar fields sits in a PCL record.
struct FieldSlot {
  std::uint32_t offset = 0;
  std::uint8_t datatype = 0;
};

enum class Target { kFloat, kInt8, kInt16 };

struct RadarFieldSpec {
  const char* name;
  Target target;
};

// File order of the nuScenes radar fields and the C++ type each one lands in.
constexpr std::array<RadarFieldSpec, 18> kRadarFields = {{
    {"x", Target::kFloat},
    {"y", Target::kFloat},
    {"z", Target::kFloat},
    {"dyn_prop", Target::kInt8},
    {"id", Target::kInt16},
    {"rcs", Target::kFloat},
    {"vx", Target::kFloat},
    {"vy", Target::kFloat},
    {"vx_comp", Target::kFloat},
    {"vy_comp", Target::kFloat},
    {"is_quality_valid", Target::kInt8},
    {"ambig_state", Target::kInt8},
    {"x_rms", Target::kInt8},
    {"y_rms", Target::kInt8},
    {"invalid_state", Target::kInt8},
    {"pdh0", Target::kInt8},
    {"vx_rms", Target::kInt8},
    {"vy_rms", Target::kInt8},
}};

void Assign(RadarDetection& d, std::size_t field, double v) {
  const auto f = static_cast<float>(v);
  switch (field) {
    case 0:
      d.x_m = f;
      break;
    case 1:
      d.y_m = f;
      break;
    case 2:
      d.z_m = f;
      break;
    case 3:
      d.dyn_prop = static_cast<std::int8_t>(v);
      break;
    case 4:
      d.id = static_cast<std::int16_t>(v);
      break;
    case 5:
      d.rcs_dbsm = f;
      break;
    case 6:
      d.vx_mps = f;
      break;
    case 7:
      d.vy_mps = f;
      break;
    case 8:
      d.vx_comp_mps = f;
      break;
    case 9:
      d.vy_comp_mps = f;
      break;
    case 10:
      d.is_quality_valid = static_cast<std::int8_t>(v);
      break;
    case 11:
      d.ambig_state = static_cast<std::int8_t>(v);
      break;
    case 12:
      d.x_rms = static_cast<std::int8_t>(v);
      break;
    case 13:
      d.y_rms = static_cast<std::int8_t>(v);
      break;
    case 14:
      d.invalid_state = static_cast<std::int8_t>(v);
      break;
    case 15:
      d.pdh0 = static_cast<std::int8_t>(v);
      break;
    case 16:
      d.vx_rms = static_cast<std::int8_t>(v);
      break;
    case 17:
      d.vy_rms = static_cast<std::int8_t>(v);
      break;
    default:
      break;
  }
}

bool FitsTarget(Target target, double v) {
  switch (target) {
    case Target::kFloat:
      return true;
    case Target::kInt8:
      return v == std::floor(v) && v >= -128.0 && v <= 127.0;
    case Target::kInt16:
      return v == std::floor(v) && v >= -32768.0 && v <= 32767.0;
  }
  return false;
}

}  // namespace

const std::vector<std::string>& NuScenesRadarFieldNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const RadarFieldSpec& spec : kRadarFields) out.emplace_back(spec.name);
    return out;
  }();
  return names;
}

PcdHeader ReadPcdHeader(const fs::path& path) {
  CheckPathIsReadableFile(path);
  const std::uint64_t file_bytes = FileBytes(path);
  if (file_bytes == 0) Fail(path, "is empty");
  const std::string text = ReadBytes(path, 0, std::min<std::uint64_t>(file_bytes, kMaxHeaderBytes));

  PcdHeader header;
  bool have_fields = false, have_size = false, have_type = false, have_count = false;
  bool have_width = false, have_height = false, have_points = false, have_viewpoint = false;
  std::vector<std::string_view> sizes, types, counts;
  std::size_t pos = 0;
  int line_number = 0;
  bool have_data = false;
  while (!have_data) {
    const std::size_t eol = text.find('\n', pos);
    if (eol == std::string::npos) {
      if (text.size() >= kMaxHeaderBytes) {
        Fail(path, fmt::format("no DATA line in the first {} bytes: not a PCD file", kMaxHeaderBytes));
      }
      Fail(path, "header ends before its DATA line (truncated file?)");
    }
    ++line_number;
    std::string_view line(text.data() + pos, eol - pos);
    pos = eol + 1;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    const bool printable = std::all_of(line.begin(), line.end(), [](char c) {
      return c == '\t' || (static_cast<unsigned char>(c) >= 0x20 && static_cast<unsigned char>(c) < 0x7f);
    });
    if (!printable) Fail(path, fmt::format("header line {} is not text: not a PCD file", line_number));
    if (line.empty() || line.front() == '#') continue;
    std::vector<std::string_view> tokens = Tokens(line);
    if (tokens.empty()) continue;
    const std::string_view key = tokens.front();
    tokens.erase(tokens.begin());
    auto once = [&](bool& seen) {
      if (seen) Fail(path, fmt::format("header has a second {} line (line {})", key, line_number));
      seen = true;
    };
    auto need_one = [&]() -> std::string_view {
      if (tokens.size() != 1) {
        Fail(path, fmt::format("header {} needs exactly one value, got {}", key, tokens.size()));
      }
      return tokens.front();
    };
    if (key == "VERSION") {
      header.version = std::string(need_one());
    } else if (key == "FIELDS") {
      once(have_fields);
      if (tokens.empty()) Fail(path, "header FIELDS lists no field");
      for (const std::string_view t : tokens) header.fields.push_back(PcdField{std::string(t), 0, 'F', 1});
    } else if (key == "SIZE") {
      once(have_size);
      sizes = tokens;
    } else if (key == "TYPE") {
      once(have_type);
      types = tokens;
    } else if (key == "COUNT") {
      once(have_count);
      counts = tokens;
    } else if (key == "WIDTH") {
      once(have_width);
      header.width = ParseNumber<std::uint64_t>(path, key, need_one());
    } else if (key == "HEIGHT") {
      once(have_height);
      header.height = ParseNumber<std::uint64_t>(path, key, need_one());
    } else if (key == "VIEWPOINT") {
      once(have_viewpoint);
      if (tokens.size() != 7) Fail(path, fmt::format("header VIEWPOINT needs 7 values, got {}", tokens.size()));
      for (std::size_t i = 0; i < 7; ++i) header.viewpoint[i] = ParseDouble(path, key, tokens[i]);
    } else if (key == "POINTS") {
      once(have_points);
      header.points = ParseNumber<std::uint64_t>(path, key, need_one());
    } else if (key == "DATA") {
      header.data = std::string(need_one());
      have_data = true;
    } else {
      Fail(path, fmt::format("header line {} has unknown key '{}'", line_number, key));
    }
  }
  header.header_bytes = pos;

  if (!have_fields) Fail(path, "header has no FIELDS line");
  const std::size_t n = header.fields.size();
  auto check_len = [&](bool have, const std::vector<std::string_view>& values, const char* key) {
    if (!have) Fail(path, fmt::format("header has no {} line", key));
    if (values.size() != n) {
      Fail(path, fmt::format("header {} has {} entries but FIELDS has {}", key, values.size(), n));
    }
  };
  check_len(have_size, sizes, "SIZE");
  check_len(have_type, types, "TYPE");
  if (have_count) check_len(have_count, counts, "COUNT");
  for (std::size_t i = 0; i < n; ++i) {
    PcdField& f = header.fields[i];
    f.size_bytes = ParseNumber<int>(path, "SIZE", sizes[i]);
    if (types[i].size() != 1 || std::string_view("FIU").find(types[i][0]) == std::string_view::npos) {
      Fail(path, fmt::format("header TYPE of field '{}' is '{}', expected F, I or U", f.name, types[i]));
    }
    f.type = types[i][0];
    f.count = have_count ? ParseNumber<int>(path, "COUNT", counts[i]) : 1;
    const bool size_ok = f.type == 'F' ? (f.size_bytes == 4 || f.size_bytes == 8)
                                       : (f.size_bytes == 1 || f.size_bytes == 2 || f.size_bytes == 4);
    if (!size_ok) {
      Fail(path, fmt::format("header field '{}' has TYPE {} with SIZE {}, which PCD does not define", f.name, f.type,
                             f.size_bytes));
    }
    if (f.count < 1) Fail(path, fmt::format("header COUNT of field '{}' is {}, must be >= 1", f.name, f.count));
    header.point_step_bytes += static_cast<std::uint64_t>(f.size_bytes) * static_cast<std::uint64_t>(f.count);
  }
  if (!have_width) Fail(path, "header has no WIDTH line");
  if (!have_height) Fail(path, "header has no HEIGHT line");
  if (!have_points) Fail(path, "header has no POINTS line");
  if (header.height != 0 && header.width > std::numeric_limits<std::uint64_t>::max() / header.height) {
    Fail(path, "header WIDTH x HEIGHT overflows");
  }
  if (header.width * header.height != header.points) {
    Fail(path, fmt::format("header WIDTH {} x HEIGHT {} = {} disagrees with POINTS {}", header.width, header.height,
                           header.width * header.height, header.points));
  }
  if (header.data != "ascii" && header.data != "binary" && header.data != "binary_compressed") {
    Fail(path, fmt::format("header DATA is '{}', expected ascii, binary or binary_compressed", header.data));
  }
  // Every point needs at least one byte (ascii) or point_step bytes (binary), so POINTS can never
  // exceed the file size; checking here keeps the size arithmetic below from overflowing.
  if (header.points > file_bytes) {
    Fail(path, fmt::format("header POINTS {} is larger than the whole file ({} bytes)", header.points, file_bytes));
  }
  return header;
}

RadarPcd ReadRadarPcd(const fs::path& path) {
  RadarPcd result;
  result.header = ReadPcdHeader(path);
  const PcdHeader& header = result.header;
  result.file_bytes = FileBytes(path);

  // Every radar field must be there, once, with one element.
  for (const RadarFieldSpec& spec : kRadarFields) {
    const auto matches = std::count_if(header.fields.begin(), header.fields.end(),
                                       [&](const PcdField& f) { return f.name == spec.name; });
    if (matches == 0) Fail(path, fmt::format("lacks the required radar field '{}'", spec.name));
    if (matches > 1) Fail(path, fmt::format("lists the radar field '{}' twice", spec.name));
    const auto field = std::find_if(header.fields.begin(), header.fields.end(),
                                    [&](const PcdField& f) { return f.name == spec.name; });
    if (field->count != 1) {
      Fail(path, fmt::format("radar field '{}' has COUNT {}, expected 1", spec.name, field->count));
    }
  }
  if (header.points == 0) return result;

  if (header.data == "binary") {
    const std::uint64_t data_bytes = header.points * header.point_step_bytes;
    const std::uint64_t data_end = header.header_bytes + data_bytes;
    if (data_end > result.file_bytes) {
      Fail(path, fmt::format("POINTS {} needs {} data bytes after the {}-byte header but only {} follow "
                             "(truncated file, or POINTS larger than the data)",
                             header.points, data_bytes, header.header_bytes, result.file_bytes - header.header_bytes));
    }
    result.trailing_bytes = result.file_bytes - data_end;
    if (result.trailing_bytes > 0) {
      const std::string tail = ReadBytes(path, data_end, result.trailing_bytes);
      result.trailing_bytes_all_zero = std::all_of(tail.begin(), tail.end(), [](char c) { return c == 0; });
      // nuScenes pads to 4096 + step · N; a size that fits another N means POINTS is wrong and the
      // zero padding would be read as points (or real points would be dropped).
      if (result.file_bytes > kNuScenesPaddingBytes &&
          (result.file_bytes - kNuScenesPaddingBytes) % header.point_step_bytes == 0) {
        const std::uint64_t layout_points = (result.file_bytes - kNuScenesPaddingBytes) / header.point_step_bytes;
        if (layout_points != header.points) {
          Fail(path,
               fmt::format("POINTS {} disagrees with the data: a nuScenes radar file of {} bytes "
                           "holds {} points (4096 + {} x {})",
                           header.points, result.file_bytes, layout_points, header.point_step_bytes, layout_points));
        }
      }
      if (!result.trailing_bytes_all_zero) {
        Fail(path, fmt::format("the {} bytes after the {} declared points are not zero padding "
                               "(POINTS smaller than the data?)",
                               result.trailing_bytes, header.points));
      }
    }
  }

  if (header.data == "binary_compressed") {
    // Two uint32 sizes precede the LZF block; check them before PCL allocates what they claim.
    const std::string sizes = ReadBytes(path, header.header_bytes, 8);
    if (sizes.size() < 8) Fail(path, "binary_compressed data ends before its two block sizes");
    std::uint32_t compressed = 0, uncompressed = 0;
    std::memcpy(&compressed, sizes.data(), 4);
    std::memcpy(&uncompressed, sizes.data() + 4, 4);
    const std::uint64_t available = result.file_bytes - header.header_bytes - 8;
    if (compressed > available) {
      Fail(path, fmt::format("binary_compressed block claims {} bytes but only {} follow (truncated file)", compressed,
                             available));
    }
    if (uncompressed != header.points * header.point_step_bytes) {
      Fail(path,
           fmt::format("binary_compressed block unpacks to {} bytes but POINTS {} x {} bytes needs {}", uncompressed,
                       header.points, header.point_step_bytes, header.points * header.point_step_bytes));
    }
  }
  if (header.data == "ascii") CheckAsciiBlock(path, header);

  SilencePcl();
  pcl::PCDReader reader;
  pcl::PCLPointCloud2 cloud;
  Eigen::Vector4f origin;
  Eigen::Quaternionf orientation;
  int pcd_version = 0;
  if (reader.read(path.string(), cloud, origin, orientation, pcd_version) != 0) {
    Fail(path, fmt::format("the {} point block could not be decoded (corrupt or truncated data)", header.data));
  }
  if (static_cast<std::uint64_t>(cloud.width) * cloud.height != header.points ||
      cloud.data.size() != header.points * cloud.point_step) {
    Fail(path, fmt::format("the {} point block holds {} bytes, expected {} points of {} bytes", header.data,
                           cloud.data.size(), header.points, cloud.point_step));
  }

  std::array<FieldSlot, kRadarFields.size()> slots{};
  for (std::size_t k = 0; k < kRadarFields.size(); ++k) {
    const auto it = std::find_if(cloud.fields.begin(), cloud.fields.end(),
                                 [&](const pcl::PCLPointField& f) { return f.name == kRadarFields[k].name; });
    if (it == cloud.fields.end()) Fail(path, fmt::format("PCL lost the radar field '{}'", kRadarFields[k].name));
    slots[k] = FieldSlot{it->offset, it->datatype};
  }

  result.detections.resize(header.points);
  for (std::size_t i = 0; i < header.points; ++i) {
    const std::uint8_t* record = cloud.data.data() + i * cloud.point_step;
    RadarDetection& d = result.detections[i];
    for (std::size_t k = 0; k < kRadarFields.size(); ++k) {
      double v = 0.0;
      if (!LoadAsDouble(record + slots[k].offset, slots[k].datatype, v)) {
        Fail(path, fmt::format("radar field '{}' has a PCL datatype ({}) this reader does not know",
                               kRadarFields[k].name, slots[k].datatype));
      }
      if (!FitsTarget(kRadarFields[k].target, v)) {
        Fail(path, fmt::format("radar field '{}' of point {} holds {}, which does not fit its {} type",
                               kRadarFields[k].name, i, v, kRadarFields[k].target == Target::kInt8 ? "int8" : "int16"));
      }
      Assign(d, k, v);
    }
  }

  // nuScenes devkit convention: a NaN anywhere in the first point marks an empty cloud.
  const RadarDetection& first = result.detections.front();
  if (std::isnan(first.x_m) || std::isnan(first.y_m) || std::isnan(first.z_m) || std::isnan(first.rcs_dbsm) ||
      std::isnan(first.vx_mps) || std::isnan(first.vy_mps) || std::isnan(first.vx_comp_mps) ||
      std::isnan(first.vy_comp_mps)) {
    result.detections.clear();
    result.empty_by_nan_marker = true;
  }
  return result;
}

void WriteRadarPcd(const fs::path& path, const std::vector<RadarDetection>& detections) {
  // The packed 43-byte record of the real files; PCL writes header and body.
  pcl::PCLPointCloud2 cloud;
  cloud.height = 1;
  std::uint32_t offset = 0;
  for (const RadarFieldSpec& spec : kRadarFields) {
    pcl::PCLPointField f;
    f.name = spec.name;
    f.offset = offset;
    f.count = 1;
    f.datatype = spec.target == Target::kFloat   ? pcl::PCLPointField::FLOAT32
                 : spec.target == Target::kInt16 ? pcl::PCLPointField::INT16
                                                 : pcl::PCLPointField::INT8;
    offset += spec.target == Target::kFloat ? 4 : spec.target == Target::kInt16 ? 2 : 1;
    cloud.fields.push_back(f);
  }
  cloud.point_step = offset;
  // An empty cycle is one all-NaN point (the nuScenes devkit's marker of an empty cloud).
  std::vector<RadarDetection> nan_point;
  if (detections.empty()) {
    RadarDetection d;
    d.x_m = d.y_m = d.z_m = d.rcs_dbsm = d.vx_mps = d.vy_mps = d.vx_comp_mps = d.vy_comp_mps =
        std::numeric_limits<float>::quiet_NaN();
    nan_point.push_back(d);
  }
  const std::vector<RadarDetection>& points = detections.empty() ? nan_point : detections;
  cloud.width = static_cast<std::uint32_t>(points.size());
  cloud.row_step = cloud.point_step * cloud.width;
  cloud.is_dense = false;
  cloud.data.resize(static_cast<std::size_t>(cloud.row_step));
  for (std::size_t i = 0; i < points.size(); ++i) {
    const RadarDetection& d = points[i];
    std::uint8_t* out = cloud.data.data() + i * cloud.point_step;
    auto put = [&out](const auto& value) {
      std::memcpy(out, &value, sizeof(value));
      out += sizeof(value);
    };
    put(d.x_m), put(d.y_m), put(d.z_m), put(d.dyn_prop), put(d.id), put(d.rcs_dbsm), put(d.vx_mps), put(d.vy_mps);
    put(d.vx_comp_mps), put(d.vy_comp_mps), put(d.is_quality_valid), put(d.ambig_state), put(d.x_rms);
    put(d.y_rms), put(d.invalid_state), put(d.pdh0), put(d.vx_rms), put(d.vy_rms);
  }
  SilencePcl();
  WriteFileAtomicallyAt(path, [&](const fs::path& tmp) {
    pcl::PCDWriter writer;
    if (writer.writeBinary(tmp.string(), cloud) != 0) return false;
    // nuScenes pads its files with zeros to 4096 + 43·N bytes.
    std::error_code ec;
    const std::uint64_t size = fs::file_size(tmp, ec);
    const std::uint64_t want = 4096 + static_cast<std::uint64_t>(cloud.row_step);
    if (ec) return false;
    if (size < want) {
      std::ofstream pad(tmp, std::ios::binary | std::ios::app);
      const std::string zeros(want - size, '\0');
      pad.write(zeros.data(), static_cast<std::streamsize>(zeros.size()));
      if (!pad) return false;
    }
    return true;
  });
}

std::optional<NuScenesFileName> ParseNuScenesFileName(std::string_view file_name) {
  const std::size_t first = file_name.find("__");
  if (first == std::string_view::npos || first == 0) return std::nullopt;
  const std::size_t second = file_name.find("__", first + 2);
  if (second == std::string_view::npos || second == first + 2) return std::nullopt;
  const std::string_view rest = file_name.substr(second + 2);
  const std::size_t dot = rest.find('.');
  const std::string_view digits = rest.substr(0, dot);
  if (digits.empty() || !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    return std::nullopt;
  }
  NuScenesFileName out;
  out.log = std::string(file_name.substr(0, first));
  out.channel = std::string(file_name.substr(first + 2, second - first - 2));
  const auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), out.stamp_us);
  if (ec != std::errc()) return std::nullopt;
  return out;
}

}  // namespace parmg
