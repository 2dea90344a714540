// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/io/lidar_pcd_bin.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <string>

#include "parmg/core/error.hpp"
#include "parmg/io/map_writers.hpp"

namespace parmg {
namespace {

namespace fs = std::filesystem;

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};

std::string Reason() {
  return errno != 0 ? std::strerror(errno) : "unknown error";
}

}  // namespace

void ReadLidarPcdBin(const fs::path& path, std::vector<LidarPoint>& out) {
  errno = 0;
  const std::unique_ptr<std::FILE, FileCloser> file(std::fopen(path.c_str(), "rb"));
  if (!file) throw InputError(path.string() + ": cannot open LiDAR sweep: " + Reason());
  struct stat status {};
  if (::fstat(::fileno(file.get()), &status) != 0 || !S_ISREG(status.st_mode)) {
    throw InputError(path.string() + ": not a file");
  }
  if (std::fseek(file.get(), 0, SEEK_END) != 0) throw InputError(path.string() + ": cannot read: " + Reason());
  const long size = std::ftell(file.get());
  if (size < 0) throw InputError(path.string() + ": cannot read: " + Reason());
  std::rewind(file.get());
  const auto bytes = static_cast<std::size_t>(size);
  if (bytes % kLidarRecordBytes != 0) {
    throw InputError(path.string() + ": " + std::to_string(bytes) +
                     " bytes is not a whole number of 20-byte points (x, y, z, intensity, ring float32): "
                     "truncated or not a nuScenes .pcd.bin");
  }
  out.resize(bytes / kLidarRecordBytes);
  if (!out.empty() && std::fread(out.data(), kLidarRecordBytes, out.size(), file.get()) != out.size()) {
    throw InputError(path.string() + ": cannot read " + std::to_string(bytes) + " bytes: " + Reason());
  }
  static constexpr const char* kFields[] = {"x", "y", "z", "intensity", "ring"};
  for (std::size_t i = 0; i < out.size(); ++i) {
    const LidarPoint& p = out[i];
    // One test a point on the fast path; the field is found only for the message.
    if (std::isfinite(p.x + p.y + p.z + p.intensity + p.ring)) continue;
    const float values[] = {p.x, p.y, p.z, p.intensity, p.ring};
    for (int f = 0; f < 5; ++f) {
      if (!std::isfinite(values[f])) {
        throw InputError(path.string() + ": point " + std::to_string(i) + " field " + kFields[f] + " is " +
                         (std::isnan(values[f]) ? "NaN" : "infinite"));
      }
    }
    // Finite fields whose sum overflowed: fine.
  }
}

void ReadLidarCsv(const fs::path& path, std::vector<LidarPoint>& out) {
  std::ifstream in(path);
  std::error_code ec;
  if (!in || !fs::is_regular_file(path, ec)) throw InputError(path.string() + ": cannot open LiDAR sweep");
  out.clear();
  std::string line;
  for (std::size_t n = 1; std::getline(in, line); ++n) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    float v[5];
    const char* p = line.data();
    const char* end = line.data() + line.size();
    for (int f = 0; f < 5; ++f) {
      while (p < end && (*p == ' ' || *p == '\t')) ++p;
      const auto [next, err] = std::from_chars(p, end, v[f]);
      if (err != std::errc() || !std::isfinite(v[f]))
        throw InputError(path.string() + ":" + std::to_string(n) +
                         ": expected five finite numbers x, y, z, "
                         "intensity, ring");
      p = next;
      while (p < end && (*p == ' ' || *p == '\t' || *p == '\r')) ++p;
      if (f < 4) {
        if (p >= end || *p != ',')
          throw InputError(path.string() + ":" + std::to_string(n) + ": expected five comma-separated numbers");
        ++p;
      }
    }
    if (p != end) throw InputError(path.string() + ":" + std::to_string(n) + ": more than five fields");
    out.push_back({v[0], v[1], v[2], v[3], v[4]});
  }
}

std::vector<LidarPoint> ReadLidarPcdBin(const fs::path& path) {
  std::vector<LidarPoint> points;
  ReadLidarPcdBin(path, points);
  return points;
}

void WriteLidarPcdBin(const fs::path& path, const std::vector<LidarPoint>& points) {
  WriteFileAtomicallyAt(path, [&](const fs::path& temporary) {
    errno = 0;
    std::FILE* f = std::fopen(temporary.c_str(), "wb");
    if (f == nullptr) return false;
    const bool wrote =
        points.empty() || std::fwrite(points.data(), kLidarRecordBytes, points.size(), f) == points.size();
    const bool flushed = std::fflush(f) == 0;
    const bool closed = std::fclose(f) == 0;
    return wrote && flushed && closed;
  });
}

}  // namespace parmg
