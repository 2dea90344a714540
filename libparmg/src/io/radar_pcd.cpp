// SPDX-License-Identifier: BSD-3-Clause
// Reading and writing nuScenes radar PCDs. The header is parsed once, by radar_pcd_header.cpp, and
// its result drives the body: DATA binary with exactly the nuScenes record (every real file) is
// decoded here from kNuScenesRadarFields; any other record, ascii and binary_compressed go to
// PCL's body decoders, fed the same parsed header (PCL never parses the header itself).
#include "parmg/io/radar_pcd.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <mutex>
#include <optional>
#include <sstream>
#include <type_traits>
#include <variant>

#include <fmt/format.h>
#include <pcl/PCLPointCloud2.h>
#include <pcl/common/io.h>
#include <pcl/console/print.h>
#include <pcl/io/pcd_io.h>

#include "parmg/core/error.hpp"
#include "parmg/io/map_writers.hpp"
#include "parmg/io/radar_pcd_fields.hpp"
#include "radar_pcd_header.hpp"

namespace parmg {
namespace {

namespace fs = std::filesystem;
using pcd_detail::Fail;

// nuScenes radar files are padded with zeros to 4096 + point_step · N bytes.
constexpr std::uint64_t kNuScenesPaddingBytes = 4096;

// POINTS · point step; a header with huge COUNTs could overflow it, which is refused.
std::uint64_t BlockBytes(const fs::path& path, const PcdHeader& header) {
  if (header.points > std::numeric_limits<std::uint64_t>::max() / header.point_step_bytes) {
    Fail(path, fmt::format("POINTS {} x {} bytes per point overflows", header.points, header.point_step_bytes));
  }
  return header.points * header.point_step_bytes;
}

// Every radar field must be there, once, with one element; other fields may come along.
void CheckRadarFields(const fs::path& path, const PcdHeader& header) {
  for (const RadarPcdFieldSpec& spec : kNuScenesRadarFields) {
    const auto named = [&](const PcdField& f) { return f.name == spec.name; };
    const auto matches = std::count_if(header.fields.begin(), header.fields.end(), named);
    if (matches == 0) Fail(path, fmt::format("lacks the required radar field '{}'", spec.name));
    if (matches > 1) Fail(path, fmt::format("lists the radar field '{}' twice", spec.name));
    const auto field = std::find_if(header.fields.begin(), header.fields.end(), named);
    if (field->count != 1) {
      Fail(path, fmt::format("radar field '{}' has COUNT {}, expected 1", spec.name, field->count));
    }
  }
}

// The binary block must be in the file, and whatever follows it must be the nuScenes zero padding
// of exactly POINTS records: otherwise POINTS is wrong and padding would be read as points.
void CheckBinaryBlock(const fs::path& path, const PcdHeader& header, const std::string& bytes, RadarPcd& result) {
  const std::uint64_t file_bytes = bytes.size();
  const std::uint64_t data_bytes = BlockBytes(path, header);
  if (data_bytes > file_bytes - header.header_bytes) {
    Fail(path, fmt::format("POINTS {} needs {} data bytes after the {}-byte header but only {} follow "
                           "(truncated file, or POINTS larger than the data)",
                           header.points, data_bytes, header.header_bytes, file_bytes - header.header_bytes));
  }
  const std::uint64_t data_end = header.header_bytes + data_bytes;
  result.trailing_bytes = file_bytes - data_end;
  if (result.trailing_bytes == 0) return;
  result.trailing_bytes_all_zero =
      std::all_of(bytes.begin() + static_cast<std::ptrdiff_t>(data_end), bytes.end(), [](char c) { return c == 0; });
  if (file_bytes > kNuScenesPaddingBytes && (file_bytes - kNuScenesPaddingBytes) % header.point_step_bytes == 0) {
    const std::uint64_t layout_points = (file_bytes - kNuScenesPaddingBytes) / header.point_step_bytes;
    if (layout_points != header.points) {
      Fail(path, fmt::format("POINTS {} disagrees with the data: a nuScenes radar file of {} bytes "
                             "holds {} points (4096 + {} x {})",
                             header.points, file_bytes, layout_points, header.point_step_bytes, layout_points));
    }
  }
  if (!result.trailing_bytes_all_zero) {
    Fail(path, fmt::format("the {} bytes after the {} declared points are not zero padding "
                           "(POINTS smaller than the data?)",
                           result.trailing_bytes, header.points));
  }
}

// Two uint32 sizes precede the LZF block; check them before PCL allocates or reads what they claim.
void CheckCompressedBlock(const fs::path& path, const PcdHeader& header, const std::string& bytes) {
  const std::uint64_t available = bytes.size() - header.header_bytes;
  if (available < 8) Fail(path, "binary_compressed data ends before its two block sizes");
  std::uint32_t compressed = 0, uncompressed = 0;
  std::memcpy(&compressed, bytes.data() + header.header_bytes, 4);
  std::memcpy(&uncompressed, bytes.data() + header.header_bytes + 4, 4);
  if (compressed > available - 8) {
    Fail(path, fmt::format("binary_compressed block claims {} bytes but only {} follow (truncated file)", compressed,
                           available - 8));
  }
  const std::uint64_t data_bytes = BlockBytes(path, header);
  if (uncompressed != data_bytes) {
    Fail(path, fmt::format("binary_compressed block unpacks to {} bytes but POINTS {} x {} bytes needs {}",
                           uncompressed, header.points, header.point_step_bytes, data_bytes));
  }
  // An LZF back reference of 3 bytes makes at most 264, so no block unpacks to more than 88 times
  // its size: a larger claim is corrupt, and PCL would allocate it twice before finding out.
  if (uncompressed > 88 * static_cast<std::uint64_t>(compressed) + 8) {
    Fail(path, fmt::format("binary_compressed block of {} bytes claims to unpack to {}, more than LZF can", compressed,
                           uncompressed));
  }
}

// What is wrong with an ascii token of field 'f', or nullopt. PCL's decoder reads a token with
// `>>` or, when the token before used its stream up, with atof, casts to the field's type without
// a check and reads "nan" as 0 in integer fields, so only what both read as written passes: in an
// integer field a decimal integer that its SIZE and TYPE hold (PCL would wrap 300 in an I1 and
// read 1.5 as 1, 1e2 as 1), in a float field a decimal number, nan or inf, finite ones within its
// SIZE (PCL reads 0x10 as 0 or 16, and 1e39 overflows an F4).
std::optional<std::string> AsciiTokenProblem(const PcdField& f, std::string_view token) {
  if (f.type != 'F') {
    const std::int64_t lo = f.type == 'U' ? 0 : -(std::int64_t{1} << (8 * f.size_bytes - 1));
    const std::int64_t hi = (std::int64_t{1} << (8 * f.size_bytes - (f.type == 'U' ? 0 : 1))) - 1;
    const bool plus = !token.empty() && token.front() == '+';
    const std::string_view digits = plus ? token.substr(1) : token;
    std::int64_t v = 0;
    const auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), v);
    const bool integer = !digits.empty() && !(plus && digits.front() == '-') && ec == std::errc() &&
                         ptr == digits.data() + digits.size();
    if (!integer || v < lo || v > hi) {
      return fmt::format("which is not an integer in [{}, {}] (field '{}' is {}{})", lo, hi, f.name, f.type,
                         f.size_bytes);
    }
    return std::nullopt;
  }
  std::string_view t = token;
  if (!t.empty() && (t.front() == '+' || t.front() == '-')) t.remove_prefix(1);
  const auto is = [&](std::string_view word) {
    return t.size() == word.size() && std::equal(t.begin(), t.end(), word.begin(), [](char a, char b) {
             return std::tolower(static_cast<unsigned char>(a)) == b;
           });
  };
  if (is("nan") || is("inf") || is("infinity")) return std::nullopt;
  // A decimal number: digits with at most one point, at least one digit, then an optional exponent.
  std::size_t i = 0, mantissa_digits = 0;
  bool point = false;
  for (; i < t.size() && (std::isdigit(static_cast<unsigned char>(t[i])) || (t[i] == '.' && !point)); ++i) {
    if (t[i] == '.')
      point = true;
    else
      ++mantissa_digits;
  }
  bool decimal = mantissa_digits > 0;
  if (decimal && i < t.size() && (t[i] == 'e' || t[i] == 'E')) {
    ++i;
    if (i < t.size() && (t[i] == '+' || t[i] == '-')) ++i;
    const std::size_t exponent_start = i;
    while (i < t.size() && std::isdigit(static_cast<unsigned char>(t[i]))) ++i;
    decimal = i > exponent_start;
  }
  if (!decimal || i != t.size()) {
    return fmt::format("which is not a number (field '{}' is {}{})", f.name, f.type, f.size_bytes);
  }
  const std::string s(token);
  const double v = std::strtod(s.c_str(), nullptr);
  const double max = f.size_bytes == 4 ? std::numeric_limits<float>::max() : std::numeric_limits<double>::max();
  if (!(std::abs(v) <= max)) {
    return fmt::format("which does not fit field '{}' ({}{})", f.name, f.type, f.size_bytes);
  }
  return std::nullopt;
}

// PCL's ascii decoder turns a token that is not a number into 0 without a word, so every line is
// checked here first: one line per point, as many numbers as the fields' COUNTs add up to, each
// one that PCL reads as written (AsciiTokenProblem). Like PCL, only an empty line is skipped: a
// line of blanks or a lone '\r' (a blank line of a CRLF file) would be a point of zeros to it.
void CheckAsciiBlock(const fs::path& path, const PcdHeader& header, std::string_view body) {
  std::uint64_t values_per_point = 0;
  for (const PcdField& f : header.fields) values_per_point += static_cast<std::uint64_t>(f.count);
  std::uint64_t point = 0;
  std::size_t pos = 0;
  while (point < header.points && pos < body.size()) {
    const std::size_t eol = std::min(body.find('\n', pos), body.size());
    std::string_view line = body.substr(pos, eol - pos);
    pos = eol + 1;
    if (line.empty()) continue;
    if (line.back() == '\r') line.remove_suffix(1);
    const std::vector<std::string_view> tokens = pcd_detail::Tokens(line);
    if (tokens.size() != values_per_point) {
      Fail(path, fmt::format("ascii point {} has {} values, expected {}", point, tokens.size(), values_per_point));
    }
    std::size_t k = 0;  // the fields' COUNTs add up to tokens.size()
    for (const PcdField& f : header.fields) {
      for (int c = 0; c < f.count; ++c, ++k) {
        if (const std::optional<std::string> problem = AsciiTokenProblem(f, tokens[k])) {
          Fail(path, fmt::format("ascii point {} holds '{}', {}", point, tokens[k], *problem));
        }
      }
    }
    ++point;
  }
  if (point < header.points) {
    Fail(path, fmt::format("ascii data holds {} points but POINTS says {} (truncated file?)", point, header.points));
  }
}

// True when the header declares exactly the nuScenes record: the table's fields, in its order,
// with its sizes and types, and nothing else. Only then are the table's offsets the file's.
bool IsNuScenesRecord(const PcdHeader& header) {
  return std::equal(header.fields.begin(), header.fields.end(), kNuScenesRadarFields.begin(),
                    kNuScenesRadarFields.end(), [](const PcdField& f, const RadarPcdFieldSpec& spec) {
                      return f.name == spec.name && f.size_bytes == spec.size_bytes && f.type == spec.type &&
                             f.count == spec.count;
                    });
}

// The direct path: each field is copied from its table offset into its member, whose C++ type is
// the field's SIZE and TYPE (radar_pcd_fields.hpp checks that at compile time), so no value is
// converted and none can be out of range. CheckBinaryBlock has made sure the records are there.
void DecodeNuScenesRecords(const PcdHeader& header, const std::string& bytes, std::vector<RadarDetection>& out) {
  const char* record = bytes.data() + header.header_bytes;
  out.resize(header.points);
  for (RadarDetection& d : out) {
    for (std::size_t k = 0; k < kNuScenesRadarFields.size(); ++k) {
      const char* src = record + kNuScenesRadarOffsets[k];
      std::visit([&](auto member) { std::memcpy(&(d.*member), src, sizeof(d.*member)); },
                 kNuScenesRadarFields[k].member);
    }
    record += kNuScenesRadarRecordBytes;
  }
}

void SilencePcl() {
  // PCL prints its own complaints to stderr; ours name the file, so keep only those.
  static std::once_flag once;
  std::call_once(once, [] { pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS); });
}

// The cloud PCL's own header reader would set up from this header (packed fields in file order,
// the data block sized for POINTS), so that its body decoders can run without it.
pcl::PCLPointCloud2 CloudFor(const fs::path& path, const PcdHeader& header) {
  constexpr std::uint64_t kMax = std::numeric_limits<std::uint32_t>::max();
  if (header.width > kMax || header.height > kMax || header.points > kMax || header.point_step_bytes > kMax) {
    Fail(path,
         fmt::format("POINTS {} of {} bytes each is more than PCL can decode", header.points, header.point_step_bytes));
  }
  pcl::PCLPointCloud2 cloud;
  std::uint32_t offset = 0;
  for (const PcdField& f : header.fields) {
    pcl::PCLPointField field;
    field.name = f.name;
    field.offset = offset;
    field.datatype = static_cast<std::uint8_t>(pcl::getFieldType(f.size_bytes, f.type));
    field.count = static_cast<std::uint32_t>(f.count);
    cloud.fields.push_back(field);
    offset += static_cast<std::uint32_t>(f.size_bytes) * static_cast<std::uint32_t>(f.count);  // <= point_step
  }
  cloud.width = static_cast<std::uint32_t>(header.width);
  cloud.height = static_cast<std::uint32_t>(header.height);
  cloud.point_step = offset;
  cloud.row_step = cloud.point_step * cloud.width;
  cloud.data.resize(BlockBytes(path, header));
  return cloud;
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

// Stores a decoded value in its member: floats as they come unless a wider field holds a finite
// value beyond float's range, integers only when the value is one that the member's type holds
// (the file may declare a wider or a floating type).
void Store(const fs::path& path, const RadarPcdFieldSpec& spec, std::size_t point, double v, RadarDetection& d) {
  std::visit(
      [&](auto member) {
        using T = std::remove_reference_t<decltype(d.*member)>;
        if constexpr (std::is_floating_point_v<T>) {
          if (std::isfinite(v) && std::abs(v) > std::numeric_limits<T>::max()) {
            Fail(path, fmt::format("radar field '{}' of point {} holds {}, which does not fit its float type",
                                   spec.name, point, v));
          }
        } else {
          if (v != std::floor(v) || v < std::numeric_limits<T>::min() || v > std::numeric_limits<T>::max()) {
            Fail(path, fmt::format("radar field '{}' of point {} holds {}, which does not fit its {} type", spec.name,
                                   point, v, sizeof(T) == 1 ? "int8" : "int16"));
          }
        }
        d.*member = static_cast<T>(v);
      },
      spec.member);
}

// The general path: PCL decodes the block into packed records, which are converted by field name.
void DecodeWithPcl(const fs::path& path, const PcdHeader& header, const std::string& bytes,
                   std::vector<RadarDetection>& out) {
  pcl::PCLPointCloud2 cloud = CloudFor(path, header);
  SilencePcl();
  pcl::PCDReader reader;
  int status = 0;
  if (header.data == "ascii") {
    std::istringstream body(bytes.substr(header.header_bytes));
    status = reader.readBodyASCII(body, cloud, pcl::PCDReader::PCD_V7);
  } else {
    status = reader.readBodyBinary(reinterpret_cast<const unsigned char*>(bytes.data()), cloud, pcl::PCDReader::PCD_V7,
                                   header.data == "binary_compressed", static_cast<unsigned>(header.header_bytes));
  }
  if (status != 0) {
    Fail(path, fmt::format("the {} point block could not be decoded (corrupt or truncated data)", header.data));
  }
  if (static_cast<std::uint64_t>(cloud.width) * cloud.height != header.points ||
      cloud.data.size() != header.points * cloud.point_step) {
    Fail(path, fmt::format("the {} point block holds {} bytes, expected {} points of {} bytes", header.data,
                           cloud.data.size(), header.points, cloud.point_step));
  }
  std::array<const pcl::PCLPointField*, kNuScenesRadarFields.size()> slots{};
  for (std::size_t k = 0; k < slots.size(); ++k) {
    const auto it = std::find_if(cloud.fields.begin(), cloud.fields.end(),
                                 [&](const pcl::PCLPointField& f) { return f.name == kNuScenesRadarFields[k].name; });
    if (it == cloud.fields.end())
      Fail(path, fmt::format("PCL lost the radar field '{}'", kNuScenesRadarFields[k].name));
    slots[k] = &*it;
  }
  out.resize(header.points);
  for (std::size_t i = 0; i < out.size(); ++i) {
    const std::uint8_t* record = cloud.data.data() + i * cloud.point_step;
    for (std::size_t k = 0; k < slots.size(); ++k) {
      double v = 0.0;
      if (!LoadAsDouble(record + slots[k]->offset, slots[k]->datatype, v)) {
        Fail(path, fmt::format("radar field '{}' has a PCL datatype ({}) this reader does not know",
                               kNuScenesRadarFields[k].name, slots[k]->datatype));
      }
      Store(path, kNuScenesRadarFields[k], i, v, out[i]);
    }
  }
}

// nuScenes devkit convention: a NaN in the first point marks an empty cloud.
bool IsEmptyMarker(const RadarDetection& first) {
  return std::any_of(kNuScenesRadarFields.begin(), kNuScenesRadarFields.end(), [&](const RadarPcdFieldSpec& spec) {
    const auto is_nan = [&](auto member) { return std::isnan(static_cast<double>(first.*member)); };
    return spec.nan_marker && std::visit(is_nan, spec.member);
  });
}

// The header PCL's writer gives the nuScenes record, as the real files have it.
std::string NuScenesHeader(std::size_t points) {
  std::string names, sizes, types, counts;
  for (const RadarPcdFieldSpec& f : kNuScenesRadarFields) {
    const char* sep = names.empty() ? "" : " ";
    names += fmt::format("{}{}", sep, f.name);
    sizes += fmt::format("{}{}", sep, f.size_bytes);
    types += fmt::format("{}{}", sep, f.type);
    counts += fmt::format("{}{}", sep, f.count);
  }
  return fmt::format(
      "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS {}\nSIZE {}\nTYPE {}\n"
      "COUNT {}\nWIDTH {}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {}\nDATA binary\n",
      names, sizes, types, counts, points, points);
}

}  // namespace

RadarPcd ReadRadarPcd(const fs::path& path) {
  RadarPcd result;
  result.file_bytes = pcd_detail::CheckedFileBytes(path);
  // The header comes from the first bytes alone, so a large file that is no PCD is not read whole.
  std::string bytes =
      pcd_detail::ReadBytes(path, 0, std::min<std::uint64_t>(result.file_bytes, pcd_detail::kMaxHeaderBytes));
  result.header = pcd_detail::ParsePcdHeader(path, bytes, result.file_bytes);
  const PcdHeader& header = result.header;
  CheckRadarFields(path, header);
  if (header.points == 0) return result;

  if (bytes.size() < result.file_bytes) {
    bytes += pcd_detail::ReadBytes(path, bytes.size(), result.file_bytes - bytes.size());
  }
  if (bytes.size() != result.file_bytes) Fail(path, "became shorter while it was read");
  if (header.data == "binary") {
    CheckBinaryBlock(path, header, bytes, result);
  } else if (header.data == "binary_compressed") {
    CheckCompressedBlock(path, header, bytes);
  } else {
    CheckAsciiBlock(path, header, std::string_view(bytes).substr(header.header_bytes));
  }
  if (header.data == "binary" && IsNuScenesRecord(header)) {
    DecodeNuScenesRecords(header, bytes, result.detections);
    result.decoder = PcdBodyDecoder::kNuScenesRecord;
  } else {
    DecodeWithPcl(path, header, bytes, result.detections);
    result.decoder = PcdBodyDecoder::kPcl;
  }
  if (IsEmptyMarker(result.detections.front())) {
    result.detections.clear();
    result.empty_by_nan_marker = true;
  }
  return result;
}

void WriteRadarPcd(const fs::path& path, const std::vector<RadarDetection>& detections) {
  // An empty cycle is one point with NaN in the marker fields (the nuScenes devkit's empty cloud).
  RadarDetection marker;
  for (const RadarPcdFieldSpec& spec : kNuScenesRadarFields) {
    std::visit(
        [&](auto member) {
          using T = std::remove_reference_t<decltype(marker.*member)>;
          if constexpr (std::is_floating_point_v<T>) {
            if (spec.nan_marker) marker.*member = std::numeric_limits<T>::quiet_NaN();
          }
        },
        spec.member);
  }
  const RadarDetection* points = detections.empty() ? &marker : detections.data();
  const std::size_t n = detections.empty() ? 1 : detections.size();

  std::string bytes = NuScenesHeader(n);
  const std::size_t data_begin = bytes.size();
  const std::size_t data_end = data_begin + n * kNuScenesRadarRecordBytes;
  // nuScenes pads its files with zeros to 4096 + 43·N bytes.
  bytes.resize(std::max<std::size_t>(data_end, kNuScenesPaddingBytes + n * kNuScenesRadarRecordBytes), '\0');
  for (std::size_t i = 0; i < n; ++i) {
    char* record = bytes.data() + data_begin + i * kNuScenesRadarRecordBytes;
    for (std::size_t k = 0; k < kNuScenesRadarFields.size(); ++k) {
      std::visit(
          [&](auto member) {
            std::memcpy(record + kNuScenesRadarOffsets[k], &(points[i].*member), sizeof(points[i].*member));
          },
          kNuScenesRadarFields[k].member);
    }
  }
  WriteFileAtomically(path,
                      [&](std::ostream& out) { out.write(bytes.data(), static_cast<std::streamsize>(bytes.size())); });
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
