// SPDX-License-Identifier: BSD-3-Clause
// Spinning-radar folders (parmg/io/navtech_polar.hpp): the stamps file, the PNGs (OpenCV), the
// pose sources (MRPT's interpolator).
#include "parmg/io/navtech_polar.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <utility>

#include <yaml-cpp/yaml.h>
#include <opencv2/imgcodecs.hpp>

#include "csv_poses.hpp"
#include "grey_png.hpp"
#include "parmg/core/accuracy.hpp"
#include "parmg/core/ego_view.hpp"
#include "parmg/core/error.hpp"
#include "parmg/io/lidar_reference.hpp"

namespace parmg {
namespace {

namespace fs = std::filesystem;

constexpr int kOxfordMetaColumns = 11;         // 8 bytes stamp, 2 counter, 1 valid flag
constexpr int kOxfordWidth = 3779;             // Oxford Radar RobotCar: 11 + 3768 range bins
constexpr double kOxfordRangeStep_m = 0.0432;  // shared/data/oxford_radar_polar/README.md: the fit of 0.0430-0.0434
constexpr double kCountsPerTurn = 5600.0;      // the Navtech's azimuth encoder
constexpr int kRadiateAzimuths = 400;
constexpr double kRadiateRangeStep_m = 0.173611;  // the SDK's config.yaml range_res

bool IsFile(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}
bool IsDir(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}

// A decimal stamp in seconds ("1574859771.744660272") as whole microseconds, rounded to nearest.
bool SecondsToMicros(const std::string& text, std::int64_t& us) {
  const auto dot = text.find('.');
  const std::string whole = text.substr(0, dot), frac = dot == std::string::npos ? "" : text.substr(dot + 1);
  if (whole.empty() || whole.size() > 11 || frac.size() > 9) return false;  // < 1e17 us: within MRPT's clock
  if (!std::all_of(whole.begin(), whole.end(), ::isdigit) || !std::all_of(frac.begin(), frac.end(), ::isdigit))
    return false;
  std::string f = frac;
  f.resize(9, '0');  // nanoseconds (RADIATE writes nine digits), rounded to the nearest microsecond
  us = std::stoll(whole) * 1000000 + (std::stoll(f) + 500) / 1000;
  return true;
}

// A stamp in microseconds within what MRPT's clock holds (100 ns ticks in 64 bits).
constexpr std::int64_t kMaxStampUs = std::numeric_limits<std::int64_t>::max() / 10;

bool ParseInt64(const std::string& text, std::int64_t& v) {
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  return ec == std::errc() && ptr == text.data() + text.size() && v >= 0 && v <= kMaxStampUs;
}

// Oxford: radar.timestamps, "<stamp> 1" a line; radar/<stamp>.png each.
void ListOxford(NavtechFolder& f) {
  f.stamps_file = f.dir / "radar.timestamps";
  std::ifstream in(f.stamps_file);
  std::string line;
  for (std::size_t n = 1; std::getline(in, line); ++n) {
    std::istringstream words(line);
    std::string stamp;
    if (!(words >> stamp)) continue;  // a blank line
    std::int64_t t = 0;
    const std::string where = f.stamps_file.string() + ":" + std::to_string(n);
    if (!ParseInt64(stamp, t)) throw InputError(where + ": '" + stamp + "' is not a stamp in microseconds");
    if (!f.stamps_us.empty() && t <= f.stamps_us.back())
      throw InputError(where + ": stamp " + stamp + " does not increase (previous " +
                       std::to_string(f.stamps_us.back()) + ")");
    const fs::path png = f.dir / "radar" / (stamp + ".png");
    if (!IsFile(png)) throw InputError(where + ": lists " + png.string() + ", which is not there");
    f.stamps_us.push_back(t);
    f.files.push_back(png);
  }
  if (f.files.empty()) throw InputError(f.stamps_file.string() + ": lists no scan");
  if (f.range_step_m <= 0.0) f.range_step_m = kOxfordRangeStep_m;
}

// RADIATE: Navtech_Polar.txt, "Frame: 000001 Time: 1574859771.744660" a line; Navtech_Polar/<frame>.png.
void ListRadiate(NavtechFolder& f) {
  f.stamps_file = f.dir / "Navtech_Polar.txt";
  std::ifstream in(f.stamps_file);
  std::string line;
  for (std::size_t n = 1; std::getline(in, line); ++n) {
    std::istringstream words(line);
    std::string frame_key, frame, time_key, time;
    if (!(words >> frame_key)) continue;
    const std::string where = f.stamps_file.string() + ":" + std::to_string(n);
    std::int64_t t = 0;
    if (!(words >> frame >> time_key >> time) || frame_key != "Frame:" || time_key != "Time:" ||
        !SecondsToMicros(time, t)) {
      throw InputError(where + ": expected 'Frame: <number> Time: <seconds>', got '" + line + "'");
    }
    if (!f.stamps_us.empty() && t <= f.stamps_us.back())
      throw InputError(where + ": time " + time + " does not increase");
    const fs::path png = f.dir / "Navtech_Polar" / (frame + ".png");
    if (!IsFile(png)) throw InputError(where + ": lists " + png.string() + ", which is not there");
    f.stamps_us.push_back(t);
    f.files.push_back(png);
  }
  if (f.files.empty()) throw InputError(f.stamps_file.string() + ": lists no scan");
  // The SDK's config: range_res and the LiDAR's sync offset, where the folder has it.
  const fs::path config = f.dir / "config" / "config.yaml";
  double range_res = kRadiateRangeStep_m;
  if (IsFile(config)) {
    try {
      const YAML::Node root = YAML::LoadFile(config.string());
      if (root["radar_calib"] && root["radar_calib"]["range_res"])
        range_res = root["radar_calib"]["range_res"].as<double>();
      if (root["range_res"]) range_res = root["range_res"].as<double>();
      if (root["sync"] && root["sync"]["lidar"]) f.pose_time_offset_s = root["sync"]["lidar"].as<double>();
    } catch (const YAML::Exception& e) {
      throw InputError(config.string() + ": " + e.what());
    }
    if (!(range_res > 0.0 && range_res < 1e3) || !(std::abs(f.pose_time_offset_s) < 1e6))
      throw InputError(config.string() + ": range_res must lie in (0, 1000) m and sync.lidar within 1e6 s");
  }
  if (f.range_step_m <= 0.0) f.range_step_m = range_res;
  // Sweeps come one period apart: the median gap (one sweep: the Navtech's 4 Hz).
  std::vector<std::int64_t> gaps;
  for (std::size_t i = 1; i < f.stamps_us.size(); ++i) gaps.push_back(f.stamps_us[i] - f.stamps_us[i - 1]);
  if (!gaps.empty()) {
    std::nth_element(gaps.begin(), gaps.begin() + static_cast<std::ptrdiff_t>(gaps.size() / 2), gaps.end());
    f.sweep_period_s = static_cast<double>(gaps[gaps.size() / 2]) * 1e-6;
  }
}

cv::Mat ReadGreyPng(const fs::path& file) {
  // The whole file in one read (a scan is ~0.5 MB; a byte-wise stream read took most of its time).
  std::ifstream in(file, std::ios::binary | std::ios::ate);
  const std::streamoff size = in ? static_cast<std::streamoff>(in.tellg()) : 0;
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(std::max<std::streamoff>(size, 0)));
  in.seekg(0);
  if (!bytes.empty() && !in.read(reinterpret_cast<char*>(bytes.data()), size)) bytes.clear();
  // A PNG ends with its IEND chunk: a truncated file is refused before the decoder (whose
  // libpng would print its own line too).
  static const std::uint8_t kIend[8] = {'I', 'E', 'N', 'D', 0xAE, 0x42, 0x60, 0x82};
  if (bytes.size() < 8 || std::memcmp(bytes.data() + bytes.size() - 8, kIend, 8) != 0)
    throw InputError(file.string() + ": not a readable PNG (truncated or damaged)");
  // IHDR's width and height (big-endian at bytes 16-23): a scan is a few million pixels; far more
  // is not one, and is refused before the decoder allocates it.
  constexpr std::uint64_t kMaxPixels = 64ULL << 20;
  if (bytes.size() >= 24) {
    auto be32 = [&](std::size_t at) {
      return (std::uint64_t{bytes[at]} << 24) | (std::uint64_t{bytes[at + 1]} << 16) |
             (std::uint64_t{bytes[at + 2]} << 8) | std::uint64_t{bytes[at + 3]};
    };
    if (be32(16) * be32(20) > kMaxPixels)
      throw InputError(file.string() + ": " + std::to_string(be32(16)) + " x " + std::to_string(be32(20)) +
                       " pixels: larger than any radar scan");
  }
  // Spinning radars ship 8-bit greyscale: the fast reader; any other kind through OpenCV.
  cv::Mat img = io_detail::DecodeGreyPng(bytes, file);
  if (img.empty()) {
    try {
      img = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
    } catch (const cv::Exception&) {
      img.release();
    }
  }
  if (img.empty()) throw InputError(file.string() + ": not a readable PNG (truncated or damaged)");
  if (img.type() != CV_8UC1) throw InputError(file.string() + ": not an 8-bit greyscale PNG");
  return img;
}

std::uint64_t LittleEndian(const std::uint8_t* p, int bytes) {
  std::uint64_t v = 0;
  for (int i = bytes - 1; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

NavtechSweep ReadOxford(const NavtechFolder& f, std::size_t index) {
  const fs::path& file = f.files[index];
  const cv::Mat img = ReadGreyPng(file);
  if (img.cols != kOxfordWidth && !f.range_step_given)
    throw InputError(file.string() + ": " + std::to_string(img.cols) + " pixels wide, not the Oxford format's " +
                     std::to_string(kOxfordWidth));
  if (img.cols <= kOxfordMetaColumns)
    throw InputError(file.string() + ": " + std::to_string(img.cols) + " pixels wide: no range bins after the " +
                     std::to_string(kOxfordMetaColumns) + " metadata columns");
  NavtechSweep s;
  s.file = file;
  s.stamp_us = f.stamps_us[index];
  s.range_bins = img.cols - kOxfordMetaColumns;
  s.power.reserve(static_cast<std::size_t>(img.rows) * static_cast<std::size_t>(s.range_bins));
  std::int64_t last_counter = -1;
  for (int r = 0; r < img.rows; ++r) {
    const std::uint8_t* row = img.ptr<std::uint8_t>(r);
    if (row[10] != 255) continue;  // not a valid azimuth
    const auto t = static_cast<std::int64_t>(LittleEndian(row, 8));
    const auto counter = static_cast<std::int64_t>(LittleEndian(row + 8, 2));
    const std::string where = file.string() + ": row " + std::to_string(r);
    if (static_cast<double>(counter) >= kCountsPerTurn)
      throw InputError(where + ": azimuth counter " + std::to_string(counter) + " is not below 5600");
    if (counter <= last_counter)
      throw InputError(where + ": azimuth counter " + std::to_string(counter) + " does not increase (previous " +
                       std::to_string(last_counter) + ")");
    if (!s.azimuth_us.empty() && t < s.azimuth_us.back())
      throw InputError(where + ": stamp " + std::to_string(t) + " goes backwards");
    last_counter = counter;
    s.azimuth_us.push_back(t);
    s.azimuth_rad.push_back(static_cast<double>(counter) / kCountsPerTurn * 2.0 * M_PI);
    s.power.insert(s.power.end(), row + kOxfordMetaColumns, row + img.cols);
  }
  if (s.azimuth_us.empty()) throw InputError(file.string() + ": no valid azimuth (column 10 is never 255)");
  // The file's name is its first azimuth's stamp (the dataset's convention).
  if (s.azimuth_us.front() != s.stamp_us)
    throw InputError(file.string() + ": first azimuth stamped " + std::to_string(s.azimuth_us.front()) +
                     ", out of step with " + f.stamps_file.string() + " (" + std::to_string(s.stamp_us) + ")");
  return s;
}

NavtechSweep ReadRadiate(const NavtechFolder& f, std::size_t index) {
  const fs::path& file = f.files[index];
  const cv::Mat img = ReadGreyPng(file);
  if (img.cols != kRadiateAzimuths)
    throw InputError(file.string() + ": " + std::to_string(img.cols) + " columns, not RADIATE's " +
                     std::to_string(kRadiateAzimuths) + " azimuths");
  NavtechSweep s;
  s.file = file;
  s.stamp_us = f.stamps_us[index];
  s.range_bins = img.rows;
  s.power.resize(static_cast<std::size_t>(img.rows) * static_cast<std::size_t>(img.cols));
  const int n = img.cols;
  // The sweep fills the time since the one before (the first: the median gap), so sweeps never overlap.
  const double period_us =
      index > 0 ? static_cast<double>(f.stamps_us[index] - f.stamps_us[index - 1]) : f.sweep_period_s * 1e6;
  for (int a = 0; a < n; ++a) {
    // Column a points a·0.9° clockwise from forward; the stamp is the sweep's time of arrival, so
    // the last column is swept at the stamp and the others evenly before it (docs/spinning-radar.md).
    s.azimuth_rad.push_back(2.0 * M_PI * a / n);
    s.azimuth_us.push_back(s.stamp_us - static_cast<std::int64_t>(std::llround(period_us * (n - 1 - a) / n)));
    for (int r = 0; r < img.rows; ++r) s.power[static_cast<std::size_t>(a) * img.rows + r] = img.at<std::uint8_t>(r, a);
  }
  return s;
}

double NumberAt(const std::string& text, const std::string& where) {
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used == text.size() && std::isfinite(v)) return v;
  } catch (const std::exception&) {
  }
  throw InputError(where + ": '" + text + "' is not a finite number");
}

// Oxford's chained radar odometry: row r takes scan src_r into the frame of dst_r = src_{r-1};
// x forward, y right, yaw clockwise, turned to y left and yaw anticlockwise.
void ReadOxfordOdometry(const fs::path& file, RadarPoseTrack& track) {
  const io_detail::Csv csv = io_detail::ReadCsv(file);
  const std::size_t cx = csv.Column("x"), cy = csv.Column("y"), cyaw = csv.Column("yaw"),
                    csrc = csv.Column("source_radar_timestamp"), cdst = csv.Column("destination_radar_timestamp");
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  std::int64_t previous = -1;
  for (const auto& [line, f] : csv.rows) {
    const std::string where = file.string() + ":" + std::to_string(line);
    const std::int64_t src = io_detail::Stamp(csv, line, csrc, f[csrc]),
                       dst = io_detail::Stamp(csv, line, cdst, f[cdst]);
    if (previous < 0) {
      track.Add(dst, pose);
    } else if (dst != previous) {
      throw InputError(where + ": destination " + f[cdst] + " is not the previous row's source " +
                       std::to_string(previous));
    }
    if (src <= dst) throw InputError(where + ": source " + f[csrc] + " is not later than destination " + f[cdst]);
    const double x = io_detail::Number(csv, line, cx, f[cx]), y = io_detail::Number(csv, line, cy, f[cy]),
                 yaw = io_detail::Number(csv, line, cyaw, f[cyaw]);
    Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
    step.translation() = Eigen::Vector3d(x, -y, 0.0);
    step.linear() = Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    pose = pose * step;
    track.Add(src, pose);
    previous = src;
  }
}

// RADIATE's LiDAR odometry: "frame time" then T_world_lidar row by row; LiDAR x right, y forward.
void ReadLidarPoses(const fs::path& file, double offset_s, RadarPoseTrack& track) {
  std::ifstream in(file);
  std::string line;
  Eigen::Matrix3d lidar_from_radar;
  lidar_from_radar << 0, -1, 0, 1, 0, 0, 0, 0, 1;  // radar x forward = LiDAR y, radar y left = -LiDAR x
  std::int64_t last = 0;
  bool any = false;
  for (std::size_t n = 1; std::getline(in, line); ++n) {
    const auto b = line.find_first_not_of(" \t\r");
    if (b == std::string::npos || line[b] == '#') continue;
    std::istringstream words(line);
    std::string frame, time;
    double m[12];
    const std::string where = file.string() + ":" + std::to_string(n);
    std::int64_t t = 0;
    if (!(words >> frame >> time) || !SecondsToMicros(time, t))
      throw InputError(where + ": expected 'frame time' and 12 numbers");
    for (double& v : m) {
      std::string w;
      if (!(words >> w)) throw InputError(where + ": expected 12 numbers of the pose after the time");
      v = NumberAt(w, where);
    }
    t += static_cast<std::int64_t>(std::llround(offset_s * 1e6));
    if (any && t <= last) throw InputError(where + ": time " + time + " does not increase");
    Eigen::Isometry3d world_from_lidar = Eigen::Isometry3d::Identity();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) world_from_lidar.linear()(r, c) = m[4 * r + c];
      world_from_lidar.translation()(r) = m[4 * r + 3];
    }
    const Eigen::Matrix3d r = world_from_lidar.linear();
    if (!((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-3 && r.determinant() > 0.0))
      throw InputError(where + ": the pose's 3 x 3 part is not a rotation");
    Eigen::Isometry3d world_from_radar = world_from_lidar;
    world_from_radar.linear() = world_from_lidar.linear() * lidar_from_radar;
    track.Add(t, world_from_radar);
    last = t, any = true;
  }
}

}  // namespace

struct RadarPoseTrack::Impl {
  io_detail::EgoPoses poses;
};

RadarPoseTrack::RadarPoseTrack() : impl_(std::make_unique<Impl>()) {}
RadarPoseTrack::~RadarPoseTrack() = default;
RadarPoseTrack::RadarPoseTrack(RadarPoseTrack&&) noexcept = default;
RadarPoseTrack& RadarPoseTrack::operator=(RadarPoseTrack&&) noexcept = default;

void RadarPoseTrack::Add(std::int64_t t_us, const Eigen::Isometry3d& world_from_radar) {
  impl_->poses.Add(t_us, world_from_radar);
}

bool RadarPoseTrack::Covers(std::int64_t t_us) const {
  return impl_->poses.count > 0 && t_us >= impl_->poses.first && t_us <= impl_->poses.last;
}
std::int64_t RadarPoseTrack::first_us() const {
  return impl_->poses.first;
}
std::int64_t RadarPoseTrack::last_us() const {
  return impl_->poses.last;
}

Eigen::Isometry3d RadarPoseTrack::At(std::int64_t t_us, const std::string& what) const {
  if (!Covers(t_us)) {
    throw InputError(what + ": swept at " + std::to_string(t_us) + " us, outside the poses of " + file.string() + " (" +
                     std::to_string(first_us()) + " to " + std::to_string(last_us()) + " us)");
  }
  return impl_->poses.At(t_us);
}

std::optional<NavtechLayout> NavtechLayoutOf(const fs::path& dir) {
  if (IsFile(dir / "radar.timestamps") && IsDir(dir / "radar")) return NavtechLayout::kOxford;
  if (IsFile(dir / "Navtech_Polar.txt") && IsDir(dir / "Navtech_Polar")) return NavtechLayout::kRadiate;
  return std::nullopt;
}

NavtechFolder OpenNavtechFolder(const fs::path& dir, double range_step_m) {
  const std::optional<NavtechLayout> layout = NavtechLayoutOf(dir);
  if (!layout) {
    throw InputError(dir.string() +
                     ": not a spinning-radar folder (radar.timestamps and radar/, or Navtech_Polar.txt and "
                     "Navtech_Polar/)");
  }
  NavtechFolder f;
  f.layout = *layout;
  f.dir = dir;
  f.name = fs::absolute(dir).lexically_normal().filename().string();
  if (f.name.empty()) f.name = fs::absolute(dir).lexically_normal().parent_path().filename().string();
  f.range_step_m = range_step_m;
  f.range_step_given = range_step_m > 0.0;
  if (f.layout == NavtechLayout::kOxford) {
    ListOxford(f);
  } else {
    ListRadiate(f);
  }
  // The pose source: a plain ego_poses.csv wins over the dataset's own.
  const fs::path own = f.layout == NavtechLayout::kOxford ? dir / "gt" / "radar_odometry.csv"
                                                          : dir / "derived" / "kiss_icp_lidar_poses.txt";
  f.pose_file = IsFile(dir / "ego_poses.csv") ? dir / "ego_poses.csv" : own;
  if (!IsFile(f.pose_file)) {
    throw InputError(dir.string() + ": no pose source (" + own.lexically_relative(dir).string() + " or ego_poses.csv)");
  }
  return f;
}

NavtechSweep ReadNavtechSweep(const NavtechFolder& folder, std::size_t index) {
  return folder.layout == NavtechLayout::kOxford ? ReadOxford(folder, index) : ReadRadiate(folder, index);
}

RadarPoseTrack ReadNavtechPoses(const NavtechFolder& folder) {
  RadarPoseTrack track;
  track.file = folder.pose_file;
  track.impl_->poses.file = folder.pose_file;
  if (folder.pose_file.filename() == "ego_poses.csv") {
    track.impl_->poses = io_detail::ReadEgoPoses(folder.pose_file);
  } else if (folder.layout == NavtechLayout::kOxford) {
    ReadOxfordOdometry(folder.pose_file, track);
  } else {
    ReadLidarPoses(folder.pose_file, folder.pose_time_offset_s, track);
  }
  if (track.first_us() == track.last_us()) throw InputError(folder.pose_file.string() + ": fewer than two poses");
  return track;
}

std::shared_ptr<const LidarReferenceInput> RadiateLidarStream(const NavtechFolder& folder, const RadarPoseTrack& poses,
                                                              std::string* why) {
  constexpr double kLidarAboveGround_m = 2.1;  // the ground at LiDAR z = -2.1 m (the data's README)
  auto none = [&](const std::string& reason) {
    if (why != nullptr) *why = reason;
    return std::shared_ptr<const LidarReferenceInput>();
  };
  const fs::path stamps = folder.dir / "velo_lidar.txt";
  if (folder.layout != NavtechLayout::kRadiate || !IsFile(stamps)) return none("no LiDAR stream (velo_lidar.txt)");
  Eigen::Isometry3d ego_from_lidar = Eigen::Isometry3d::Identity();
  ego_from_lidar.linear() << 0, 1, 0, -1, 0, 0, 0, 0, 1;  // LiDAR y forward = ego x, LiDAR x right = -ego y
  ego_from_lidar.translation() = Eigen::Vector3d(0.0, 0.0, kLidarAboveGround_m);
  auto input = std::make_shared<LidarReferenceInput>();
  std::ifstream in(stamps);
  std::string line;
  const auto offset_us = static_cast<std::int64_t>(std::llround(folder.pose_time_offset_s * 1e6));
  std::size_t listed = 0;
  for (std::size_t n = 1; std::getline(in, line); ++n) {
    std::istringstream words(line);
    std::string frame_key, frame, time_key, time;
    if (!(words >> frame_key)) continue;
    std::int64_t t = 0;
    if (!(words >> frame >> time_key >> time) || frame_key != "Frame:" || time_key != "Time:" ||
        !SecondsToMicros(time, t))
      throw InputError(stamps.string() + ":" + std::to_string(n) + ": expected 'Frame: <number> Time: <seconds>'");
    ++listed;
    NuScenesSweep s;
    s.channel = "velo_lidar";
    s.token = frame;
    s.stamp_us = t + offset_us;  // on the radar's clock
    s.file = folder.dir / "velo_lidar" / (frame + ".csv");
    s.filename = "velo_lidar/" + frame + ".csv";
    if (!IsFile(s.file) || !poses.Covers(s.stamp_us)) continue;
    if (!input->sweeps.empty() && s.stamp_us <= input->sweeps.back().stamp_us)
      throw InputError(stamps.string() + ":" + std::to_string(n) + ": time " + time + " does not increase");
    s.world_from_ego = poses.At(s.stamp_us, stamps.string());
    s.ego_from_sensor = ego_from_lidar;
    input->sweeps.push_back(std::move(s));
  }
  if (input->sweeps.empty())
    return none(stamps.string() + ": none of its " + std::to_string(listed) + " frames has a file within the poses");
  return input;
}

DenseScanReference::DenseScanReference(NavtechFolder folder, double min_range_m, double max_range_m,
                                       double strong_fraction, double weak_fraction)
    : folder_(std::move(folder)),
      poses_(ReadNavtechPoses(folder_)),
      min_range_m_(min_range_m),
      max_range_m_(max_range_m),
      strong_(strong_fraction),
      weak_(weak_fraction) {}

void DenseScanReference::Label(const EgoGrid& view, std::vector<std::uint8_t>& labels) const {
  const auto cells = static_cast<std::size_t>(view.size_cells * view.size_cells);
  labels.assign(cells, kUnseen);
  // 1. The sweep the view stands in.
  const auto next = std::upper_bound(folder_.stamps_us.begin(), folder_.stamps_us.end(), view.stamp_us);
  if (next == folder_.stamps_us.begin()) return;
  const NavtechSweep sweep = ReadNavtechSweep(folder_, static_cast<std::size_t>(next - folder_.stamps_us.begin()) - 1);
  // 2. Every bin in range, at its azimuth's pose, max-splatted onto the view's cells
  //    (ForEachViewCell's centres: row 0 forward, column 0 left, the reference at (n - 1) / 2).
  const auto n = view.size_cells;
  const double c = static_cast<double>(n - 1) / 2.0, cy = std::cos(view.yaw_rad), sy = std::sin(view.yaw_rad);
  std::vector<float> power(cells, -1.0F);
  const auto first = static_cast<std::int32_t>(std::ceil(min_range_m_ / folder_.range_step_m));
  const auto last = static_cast<std::int32_t>(
      std::min<double>(sweep.range_bins, std::floor(max_range_m_ / folder_.range_step_m) + 1.0));
  for (std::size_t a = 0; a < sweep.azimuth_rad.size(); ++a) {
    const Eigen::Isometry3d pose = poses_.At(sweep.azimuth_us[a], sweep.file.string());
    const double ca = std::cos(sweep.azimuth_rad[a]), sa = -std::sin(sweep.azimuth_rad[a]);  // clockwise
    const std::uint8_t* row = sweep.Row(a);
    for (std::int32_t b = std::max(first, 0); b < last; ++b) {
      const double r = b * folder_.range_step_m;
      const Eigen::Vector3d w = pose * Eigen::Vector3d(r * ca, r * sa, 0.0);
      const double dx = w.x() - view.reference_x_m, dy = w.y() - view.reference_y_m;
      const auto vr = static_cast<std::int64_t>(std::lround(c - (cy * dx + sy * dy) / view.resolution_m));
      const auto vc = static_cast<std::int64_t>(std::lround(c - (-sy * dx + cy * dy) / view.resolution_m));
      if (vr < 0 || vc < 0 || vr >= n || vc >= n) continue;
      float& p = power[static_cast<std::size_t>(vr * n + vc)];
      p = std::max(p, static_cast<float>(row[b]));
    }
  }
  // 3. The strongest cells are surfaces, the weakest free.
  std::vector<float> seen;
  for (const float p : power) {
    if (p >= 0.0F) seen.push_back(p);
  }
  if (seen.empty()) return;
  auto quantile = [&](double q) {
    const auto k = std::min(seen.size() - 1, static_cast<std::size_t>(q * static_cast<double>(seen.size())));
    std::nth_element(seen.begin(), seen.begin() + static_cast<std::ptrdiff_t>(k), seen.end());
    return seen[k];
  };
  const float strong = quantile(1.0 - strong_), weak = quantile(weak_);
  for (std::size_t i = 0; i < cells; ++i) {
    if (power[i] < 0.0F) continue;
    if (power[i] >= strong && power[i] > weak) {  // ties at a flat scan's one value are neither
      labels[i] = kVisibleSurface;
    } else if (power[i] < weak) {
      labels[i] = kVisibleFree;
    }
  }
}

}  // namespace parmg
