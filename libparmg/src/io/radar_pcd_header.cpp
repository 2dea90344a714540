// SPDX-License-Identifier: BSD-3-Clause
// The PCD header parser. It runs before any body decoder because PCL 1.13 crashes, hangs or reads
// garbage on malformed headers (DEVELOPERS.md); its result alone drives the decoding of the body.
#include "radar_pcd_header.hpp"

#include <algorithm>
#include <charconv>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <system_error>

#include <fmt/format.h>

#include "parmg/core/error.hpp"

namespace parmg::pcd_detail {
namespace {

namespace fs = std::filesystem;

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

// The header's lines as read, before the per-field lists are checked against FIELDS.
struct RawHeader {
  PcdHeader header;
  std::vector<std::string_view> sizes, types, counts;
  bool have_fields = false, have_size = false, have_type = false, have_count = false;
  bool have_width = false, have_height = false, have_points = false, have_viewpoint = false;
};

// Reads the lines up to and including DATA; each key but VERSION and DATA at most once.
RawHeader ReadHeaderLines(const fs::path& path, std::string_view text) {
  RawHeader raw;
  PcdHeader& header = raw.header;
  std::size_t pos = 0;
  int line_number = 0;
  bool have_data = false;
  while (!have_data) {
    const std::size_t eol = text.find('\n', pos);
    if (eol == std::string_view::npos) {
      if (text.size() >= kMaxHeaderBytes) {
        Fail(path, fmt::format("no DATA line in the first {} bytes: not a PCD file", kMaxHeaderBytes));
      }
      Fail(path, "header ends before its DATA line (truncated file?)");
    }
    ++line_number;
    std::string_view line = text.substr(pos, eol - pos);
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
      once(raw.have_fields);
      if (tokens.empty()) Fail(path, "header FIELDS lists no field");
      for (const std::string_view t : tokens) header.fields.push_back(PcdField{std::string(t), 0, 'F', 1});
    } else if (key == "SIZE") {
      once(raw.have_size);
      raw.sizes = tokens;
    } else if (key == "TYPE") {
      once(raw.have_type);
      raw.types = tokens;
    } else if (key == "COUNT") {
      once(raw.have_count);
      raw.counts = tokens;
    } else if (key == "WIDTH") {
      once(raw.have_width);
      header.width = ParseNumber<std::uint64_t>(path, key, need_one());
    } else if (key == "HEIGHT") {
      once(raw.have_height);
      header.height = ParseNumber<std::uint64_t>(path, key, need_one());
    } else if (key == "VIEWPOINT") {
      once(raw.have_viewpoint);
      if (tokens.size() != 7) Fail(path, fmt::format("header VIEWPOINT needs 7 values, got {}", tokens.size()));
      for (std::size_t i = 0; i < 7; ++i) header.viewpoint[i] = ParseDouble(path, key, tokens[i]);
    } else if (key == "POINTS") {
      once(raw.have_points);
      header.points = ParseNumber<std::uint64_t>(path, key, need_one());
    } else if (key == "DATA") {
      header.data = std::string(need_one());
      have_data = true;
    } else {
      Fail(path, fmt::format("header line {} has unknown key '{}'", line_number, key));
    }
  }
  header.header_bytes = pos;
  return raw;
}

// Fills SIZE, TYPE and COUNT into the fields and the record size from them.
void ApplyFieldLists(const fs::path& path, RawHeader& raw) {
  PcdHeader& header = raw.header;
  if (!raw.have_fields) Fail(path, "header has no FIELDS line");
  const std::size_t n = header.fields.size();
  auto check_len = [&](bool have, const std::vector<std::string_view>& values, const char* key) {
    if (!have) Fail(path, fmt::format("header has no {} line", key));
    if (values.size() != n) {
      Fail(path, fmt::format("header {} has {} entries but FIELDS has {}", key, values.size(), n));
    }
  };
  check_len(raw.have_size, raw.sizes, "SIZE");
  check_len(raw.have_type, raw.types, "TYPE");
  if (raw.have_count) check_len(raw.have_count, raw.counts, "COUNT");
  for (std::size_t i = 0; i < n; ++i) {
    PcdField& f = header.fields[i];
    f.size_bytes = ParseNumber<int>(path, "SIZE", raw.sizes[i]);
    const std::string_view type = raw.types[i];
    if (type.size() != 1 || std::string_view("FIU").find(type[0]) == std::string_view::npos) {
      Fail(path, fmt::format("header TYPE of field '{}' is '{}', expected F, I or U", f.name, type));
    }
    f.type = type[0];
    f.count = raw.have_count ? ParseNumber<int>(path, "COUNT", raw.counts[i]) : 1;
    const bool size_ok = f.type == 'F' ? (f.size_bytes == 4 || f.size_bytes == 8)
                                       : (f.size_bytes == 1 || f.size_bytes == 2 || f.size_bytes == 4);
    if (!size_ok) {
      Fail(path, fmt::format("header field '{}' has TYPE {} with SIZE {}, which PCD does not define", f.name, f.type,
                             f.size_bytes));
    }
    if (f.count < 1) Fail(path, fmt::format("header COUNT of field '{}' is {}, must be >= 1", f.name, f.count));
    header.point_step_bytes += static_cast<std::uint64_t>(f.size_bytes) * static_cast<std::uint64_t>(f.count);
  }
}

}  // namespace

void Fail(const fs::path& path, const std::string& what) {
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

std::uint64_t CheckedFileBytes(const fs::path& path) {
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (ec || !fs::exists(status)) Fail(path, "no such file");
  if (fs::is_directory(status)) Fail(path, "is a directory, not a PCD file");
  if (!fs::is_regular_file(status)) Fail(path, "is not a regular file");
  const std::uintmax_t bytes = fs::file_size(path, ec);
  if (ec) Fail(path, "cannot read its size: " + ec.message());
  if (bytes == 0) Fail(path, "is empty");
  return bytes;
}

std::string ReadBytes(const fs::path& path, std::uint64_t offset, std::uint64_t count) {
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail(path, "cannot be opened for reading");
  std::string buffer(count, '\0');
  in.seekg(static_cast<std::streamoff>(offset));
  in.read(buffer.data(), static_cast<std::streamsize>(count));
  buffer.resize(static_cast<std::size_t>(in.gcount()));
  return buffer;
}

PcdHeader ParsePcdHeader(const fs::path& path, std::string_view text, std::uint64_t file_bytes) {
  RawHeader raw = ReadHeaderLines(path, text.substr(0, kMaxHeaderBytes));
  ApplyFieldLists(path, raw);
  PcdHeader& header = raw.header;
  if (!raw.have_width) Fail(path, "header has no WIDTH line");
  if (!raw.have_height) Fail(path, "header has no HEIGHT line");
  if (!raw.have_points) Fail(path, "header has no POINTS line");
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
  // exceed the file size; checking here keeps the size arithmetic of the decoders from overflowing.
  if (header.points > file_bytes) {
    Fail(path, fmt::format("header POINTS {} is larger than the whole file ({} bytes)", header.points, file_bytes));
  }
  return std::move(raw.header);
}

}  // namespace parmg::pcd_detail

namespace parmg {

PcdHeader ReadPcdHeader(const std::filesystem::path& path) {
  const std::uint64_t file_bytes = pcd_detail::CheckedFileBytes(path);
  const std::string text =
      pcd_detail::ReadBytes(path, 0, std::min<std::uint64_t>(file_bytes, pcd_detail::kMaxHeaderBytes));
  return pcd_detail::ParsePcdHeader(path, text, file_bytes);
}

}  // namespace parmg
