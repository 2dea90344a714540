// SPDX-License-Identifier: BSD-3-Clause
// CSV files and interpolated ego poses (csv_poses.hpp).
#include "csv_poses.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>

#include <mrpt/poses/CPose3D.h>
#include <mrpt/poses/CPose3DQuat.h>

namespace parmg::io_detail {

namespace fs = std::filesystem;

namespace {

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    std::string field = line.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const auto b = field.find_first_not_of(" \t\r");
    const auto e = field.find_last_not_of(" \t\r");
    out.push_back(b == std::string::npos ? std::string() : field.substr(b, e - b + 1));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

}  // namespace

Csv ReadCsv(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) throw InputError(file.string() + ": file not found");
  std::ifstream in(file);
  Csv csv;
  csv.file = file;
  std::string line;
  std::size_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#') continue;
    std::vector<std::string> fields = Split(line);
    if (csv.header.empty()) {
      csv.header = std::move(fields);
      continue;
    }
    if (fields.size() != csv.header.size()) {
      throw InputError(file.string() + ":" + std::to_string(number) + ": " + std::to_string(fields.size()) +
                       " fields, the header has " + std::to_string(csv.header.size()));
    }
    csv.rows.emplace_back(number, std::move(fields));
  }
  if (csv.header.empty()) throw InputError(file.string() + ": empty (no header line)");
  return csv;
}

double Number(const Csv& csv, std::size_t line, std::size_t column, const std::string& text) {
  double v = 0.0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || ptr != text.data() + text.size() || !std::isfinite(v)) {
    throw InputError(csv.file.string() + ":" + std::to_string(line) + ": column '" + csv.header[column] + "': '" +
                     text + "' is not a finite number");
  }
  return v;
}

float FloatNumber(const Csv& csv, std::size_t line, std::size_t column, const std::string& text) {
  const double v = Number(csv, line, column, text);
  if (std::abs(v) > std::numeric_limits<float>::max()) {
    throw InputError(csv.file.string() + ":" + std::to_string(line) + ": column '" + csv.header[column] + "': '" +
                     text + "' does not fit a 32-bit float");
  }
  return static_cast<float>(v);
}

// MRPT's clock counts 100 ns ticks in 64 bits: the timestamps it can hold, in microseconds.
constexpr std::int64_t kMaxStampUs = std::numeric_limits<std::int64_t>::max() / 10;

std::int64_t Stamp(const Csv& csv, std::size_t line, std::size_t column, const std::string& text) {
  std::int64_t v = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || ptr != text.data() + text.size()) {
    throw InputError(csv.file.string() + ":" + std::to_string(line) + ": column '" + csv.header[column] + "': '" +
                     text + "' is not an integer timestamp in microseconds");
  }
  if (v > kMaxStampUs || v < -kMaxStampUs) {
    throw InputError(csv.file.string() + ":" + std::to_string(line) + ": column '" + csv.header[column] + "': " + text +
                     " us is beyond the +-" + std::to_string(kMaxStampUs) + " us that MRPT's clock holds");
  }
  return v;
}

mrpt::Clock::time_point TimeOf(std::int64_t stamp_us) {
  return mrpt::Clock::time_point(
      std::chrono::duration_cast<mrpt::Clock::duration>(std::chrono::microseconds(stamp_us)));
}

void EgoPoses::Add(std::int64_t t, const Eigen::Isometry3d& pose) {
  const Eigen::Quaterniond q(pose.linear());
  const Eigen::Vector3d p = pose.translation();
  const mrpt::math::CQuaternionDouble mq(q.w(), q.x(), q.y(), q.z());
  path.insert(TimeOf(t), mrpt::poses::CPose3D(mrpt::poses::CPose3DQuat(p.x(), p.y(), p.z(), mq)).asTPose());
  if (count == 0 || t < first) first = t;
  if (count == 0 || t > last) last = t;
  ++count;
}

Eigen::Isometry3d EgoPoses::At(std::int64_t t) const {
  mrpt::poses::CPose3D pose;
  bool valid = false;
  path.interpolate(TimeOf(std::clamp(t, first, last)), pose, valid);
  if (!valid) throw InputError(file.string() + ": cannot interpolate a pose at " + std::to_string(t) + " us");
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  const auto r = pose.getRotationMatrix();
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) out.linear()(a, b) = r(a, b);
  }
  out.translation() = Eigen::Vector3d(pose.x(), pose.y(), pose.z());
  // Finite poses can interpolate to infinite ones (1e308 to -1e308 overflows).
  if (!out.matrix().allFinite()) {
    throw InputError(file.string() + ": the pose interpolated at " + std::to_string(t) + " us is not finite");
  }
  return out;
}

// Ego poses: strictly increasing timestamps, unit quaternions.
EgoPoses ReadEgoPoses(const fs::path& file) {
  const Csv poses = ReadCsv(file);
  const std::array<std::size_t, 8> pc = {
      poses.Column("timestamp_us"), poses.Column("x"),  poses.Column("y"),  poses.Column("z"),
      poses.Column("qw"),           poses.Column("qx"), poses.Column("qy"), poses.Column("qz")};
  if (poses.rows.empty()) throw InputError(poses.file.string() + ": no poses");
  EgoPoses ego;
  ego.file = poses.file;
  std::int64_t& first = ego.first;
  std::int64_t& last = ego.last;
  for (std::size_t r = 0; r < poses.rows.size(); ++r) {
    const auto& [line, f] = poses.rows[r];
    const std::int64_t t = Stamp(poses, line, pc[0], f[pc[0]]);
    if (r > 0 && t <= last) {
      throw InputError(poses.file.string() + ":" + std::to_string(line) + ": timestamp " + std::to_string(t) +
                       " does not increase (previous " + std::to_string(last) + ")");
    }
    if (r == 0) first = t;
    last = t;
    double v[7];
    for (std::size_t k = 0; k < 7; ++k) v[k] = Number(poses, line, pc[k + 1], f[pc[k + 1]]);
    const double norm = std::sqrt(v[3] * v[3] + v[4] * v[4] + v[5] * v[5] + v[6] * v[6]);
    if (!(std::abs(norm - 1.0) < 1e-3)) {
      throw InputError(poses.file.string() + ":" + std::to_string(line) + ": rotation is not a unit quaternion");
    }
    const mrpt::math::CQuaternionDouble q(v[3] / norm, v[4] / norm, v[5] / norm, v[6] / norm);
    ego.path.insert(TimeOf(t), mrpt::poses::CPose3D(mrpt::poses::CPose3DQuat(v[0], v[1], v[2], q)).asTPose());
    ++ego.count;
  }
  return ego;
}

}  // namespace parmg::io_detail
