// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/io/map_writers.hpp"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "parmg/core/error.hpp"

namespace parmg {
namespace {

namespace fs = std::filesystem;

[[noreturn]] void Fail(const fs::path& path, const std::string& what) {
  throw InputError(path.string() + ": " + what);
}

void EncodeAtomically(const fs::path& path, const std::string& extension, const cv::Mat& image) {
  std::vector<unsigned char> bytes;
  if (!cv::imencode(extension, image, bytes)) Fail(path, "OpenCV could not encode the image");
  WriteFileAtomically(path, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  });
}

}  // namespace

namespace {

// A name no other writer of this process or of another one uses at the same time.
std::string UniqueSuffix() {
  static std::atomic<unsigned long> counter{0};
  return std::to_string(::getpid()) + "." + std::to_string(counter++);
}

// What errno says, or 'otherwise' when it says nothing.
std::string Reason(int err, const std::string& otherwise) {
  return err != 0 ? std::strerror(err) : otherwise;
}

// The pid in a staging name `.<name>.<kind>.<pid>.<n>`, or 0.
pid_t PidIn(const std::string& file, const std::string& prefix) {
  if (file.compare(0, prefix.size(), prefix) != 0) return 0;
  const std::string rest = file.substr(prefix.size());
  const std::size_t dot = rest.find('.');
  if (dot == 0 || dot == std::string::npos || rest.find_first_not_of("0123456789") != dot) return 0;
  return static_cast<pid_t>(std::stol(rest.substr(0, dot)));
}

}  // namespace

bool ProcessRuns(long pid) {
  if (pid <= 0) return false;
  if (pid == ::getpid()) return true;
  if (::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) return false;
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!std::getline(stat, line)) return true;  // no /proc: trust kill()
  const std::size_t paren = line.rfind(')');
  return paren == std::string::npos || paren + 2 >= line.size() || line[paren + 2] != 'Z';
}

void WriteFileAtomicallyAt(const fs::path& path, const std::function<bool(const fs::path&)>& write) {
  const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) Fail(path, "cannot write: folder " + dir.string() + " does not exist");
  // Same folder (so the rename is atomic), same extension (some writers go by it).
  const fs::path tmp = dir / ("." + path.filename().string() + ".tmp." + UniqueSuffix() + path.extension().string());
  bool ok = false;
  errno = 0;
  try {
    ok = write(tmp);
  } catch (...) {
    fs::remove(tmp, ec);
    throw;
  }
  const int err = errno;
  if (!ok) {
    fs::remove(tmp, ec);
    Fail(path, "cannot write: " + Reason(err, "the writer failed"));
  }
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    Fail(path, "cannot write: " + ec.message());
  }
}

void WriteFileAtomically(const fs::path& path, const std::function<void(std::ostream&)>& write) {
  WriteFileAtomicallyAt(path, [&](const fs::path& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) Fail(path, std::string("cannot write: ") + std::strerror(errno));
    write(out);
    out.flush();
    if (out) out.close();
    if (!out) Fail(path, "cannot write: " + Reason(errno, "the disk refused the data"));
    return true;
  });
}

StagedFolder::StagedFolder(fs::path path) : path_(std::move(path)) {
  const fs::path parent = path_.has_parent_path() ? path_.parent_path() : fs::path(".");
  const std::string name = path_.filename().string();
  std::error_code ec;
  // What killed runs left: their staging folders, and old folders a replacement was cut short in.
  for (const char* kind : {".partial.", ".old."}) {
    const std::string prefix = "." + name + kind;
    for (const auto& e : fs::directory_iterator(parent, ec)) {
      const pid_t pid = PidIn(e.path().filename().string(), prefix);
      if (pid > 0 && !ProcessRuns(pid)) fs::remove_all(e.path(), ec);
    }
  }
  staging_ = parent / ("." + name + ".partial." + UniqueSuffix());
  fs::create_directories(staging_, ec);
  if (ec) Fail(staging_, "cannot create: " + ec.message());
}

StagedFolder::~StagedFolder() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);
}

std::string StagedFolder::AtFinalPlace(std::string message) const {
  const std::string from = staging_.string(), to = path_.string();
  if (from.empty()) return message;
  for (std::size_t at = message.find(from); at != std::string::npos; at = message.find(from, at + to.size()))
    message.replace(at, from.size(), to);
  return message;
}

void StagedFolder::Commit() {
  std::error_code ec;
  const fs::path old = path_.parent_path() / ("." + path_.filename().string() + ".old." + UniqueSuffix());
  const bool had_old = fs::exists(path_, ec);
  if (had_old) {
    fs::rename(path_, old, ec);
    if (ec) Fail(path_, "cannot replace: " + ec.message());
  }
  fs::rename(staging_, path_, ec);
  if (ec) {
    const std::string why = ec.message();
    if (had_old) fs::rename(old, path_, ec);
    Fail(path_, "cannot replace: " + why);
  }
  committed_ = true;
  if (had_old) fs::remove_all(old, ec);
}

void WriteNpy(const fs::path& path, const EgoGrid& view) {
  // NPY 1.0: magic, version, little-endian uint16 header length, a Python dict padded with spaces
  // and a newline so that the data starts at a multiple of 64 bytes.
  std::string dict = "{'descr': '<f4', 'fortran_order': False, 'shape': (" + std::to_string(view.size_cells) + ", " +
                     std::to_string(view.size_cells) + "), }";
  const std::size_t unpadded = 10 + dict.size() + 1;
  dict.append((64 - unpadded % 64) % 64, ' ');
  dict.push_back('\n');
  const auto header_len = static_cast<std::uint16_t>(dict.size());
  WriteFileAtomically(path, [&](std::ostream& out) {
    out.write("\x93NUMPY\x01\x00", 8);
    const char len[2] = {static_cast<char>(header_len & 0xFF), static_cast<char>(header_len >> 8)};
    out.write(len, 2);
    out.write(dict.data(), static_cast<std::streamsize>(dict.size()));
    out.write(reinterpret_cast<const char*>(view.probability.data()),
              static_cast<std::streamsize>(view.probability.size() * sizeof(float)));
  });
}

void WriteRosMap(const fs::path& pgm_path, const EgoGrid& view, const CellStateThresholds& thresholds) {
  const int n = static_cast<int>(view.size_cells);
  cv::Mat gray(n, n, CV_8UC1);
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) {
      gray.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>(std::lround(255.0 * (1.0 - view.at(r, c))));
    }
  }
  EncodeAtomically(pgm_path, ".pgm", gray);
  const double half = (static_cast<double>(n) - 1.0) / 2.0 * view.resolution_m + view.resolution_m / 2.0;
  std::ostringstream yaml;
  yaml << "image: " << pgm_path.filename().string() << "\n"
       << "resolution: " << view.resolution_m << "\n"
       << "origin: [" << -half << ", " << -half << ", 0.0]\n"
       << "negate: 0\n"
       << "occupied_thresh: " << thresholds.occupied_above << "\n"
       << "free_thresh: " << thresholds.empty_below << "\n"
       << "# map frame: x = vehicle right, y = vehicle forward, (0, 0) = the reference view\n";
  fs::path yaml_path = pgm_path;
  yaml_path.replace_extension(".yaml");
  WriteFileAtomically(yaml_path, [&](std::ostream& out) { out << yaml.str(); });
}

namespace {

cv::Mat RenderMapImage(const EgoGrid& view, const CellStateThresholds& thresholds, const PngStyle& style) {
  const int n = static_cast<int>(view.size_cells);
  const int k = std::max(1, (style.min_pixels + n - 1) / n);  // pixels per cell
  cv::Mat image(n * k, n * k, CV_8UC3);
  auto lerp = [](const cv::Vec3b& a, const cv::Vec3b& b, double t) {
    return cv::Vec3b(static_cast<uchar>(a[0] + (b[0] - a[0]) * t), static_cast<uchar>(a[1] + (b[1] - a[1]) * t),
                     static_cast<uchar>(a[2] + (b[2] - a[2]) * t));
  };
  // BGR. Empty: pale to deep blue; unknown: grey; occupied: orange to dark red.
  const cv::Vec3b empty_weak(235, 215, 190), empty_sure(150, 60, 20), unknown(150, 150, 150);
  const cv::Vec3b occupied_weak(40, 170, 250), occupied_sure(20, 20, 150);
  // Each cell a k x k block: its colour into the block's first pixel row, which is then copied to
  // the other k - 1 rows.
  for (int r = 0; r < n; ++r) {
    auto* first = image.ptr<cv::Vec3b>(r * k);
    for (int c = 0; c < n; ++c) {
      const double p = view.at(r, c);
      cv::Vec3b color = unknown;
      if (p < thresholds.empty_below) {
        color = lerp(empty_weak, empty_sure, 1.0 - p / thresholds.empty_below);
      } else if (p > thresholds.occupied_above) {
        color = lerp(occupied_weak, occupied_sure, (p - thresholds.occupied_above) / (1.0 - thresholds.occupied_above));
      }
      std::fill(first + c * k, first + (c + 1) * k, color);
    }
    for (int i = 1; i < k; ++i) std::copy(first, first + n * k, image.ptr<cv::Vec3b>(r * k + i));
  }
  // The vehicle at the reference view (centre cell), forward = up.
  const double px_per_m = k / view.resolution_m;
  const cv::Point2d centre((n / 2 + 0.5) * k, (n / 2 + 0.5) * k);
  const cv::Point2d half_size(style.vehicle_width_m / 2 * px_per_m, style.vehicle_length_m / 2 * px_per_m);
  const cv::Scalar ink(255, 255, 255), outline(0, 0, 0);
  const int thick = std::max(1, k * n / 400);
  cv::rectangle(image, cv::Rect(centre - half_size, centre + half_size), outline, thick + 2);
  cv::rectangle(image, cv::Rect(centre - half_size, centre + half_size), ink, thick);
  const std::vector<cv::Point> nose = {cv::Point(centre + cv::Point2d(0, -half_size.y)),
                                       cv::Point(centre + cv::Point2d(-half_size.x, -half_size.y / 3)),
                                       cv::Point(centre + cv::Point2d(half_size.x, -half_size.y / 3))};
  cv::fillConvexPoly(image, nose, ink);
  // A metre scale bar, bottom left.
  const int bar = static_cast<int>(std::lround(style.scale_bar_m * px_per_m));
  const cv::Point a(n * k / 30, n * k - n * k / 30), b(a.x + bar, a.y);
  cv::line(image, a, b, outline, thick + 4);
  cv::line(image, a, b, ink, thick + 1);
  const double font = std::max(0.4, n * k / 1200.0);
  const std::string label = std::to_string(static_cast<int>(style.scale_bar_m)) + " m";
  cv::putText(image, label, cv::Point(a.x, a.y - 3 * thick - 4), cv::FONT_HERSHEY_SIMPLEX, font, outline, thick + 2);
  cv::putText(image, label, cv::Point(a.x, a.y - 3 * thick - 4), cv::FONT_HERSHEY_SIMPLEX, font, ink, thick);
  return image;
}

}  // namespace

void WritePng(const fs::path& path, const EgoGrid& view, const CellStateThresholds& thresholds, const PngStyle& style) {
  EncodeAtomically(path, ".png", RenderMapImage(view, thresholds, style));
}

void WritePngWithPoints(const fs::path& path, const EgoGrid& view, const std::vector<Eigen::Vector2d>& world_points,
                        const std::string& caption, const CellStateThresholds& thresholds, const PngStyle& style) {
  cv::Mat image = RenderMapImage(view, thresholds, style);
  const int n = static_cast<int>(view.size_cells), k = image.cols / std::max(1, n);
  // A world point's place in the view: ForEachViewCell's cell centres, inverted (row 0 forward,
  // column 0 left, the reference at cell (n - 1) / 2).
  const double c = (n - 1) / 2.0, cy = std::cos(view.yaw_rad), sy = std::sin(view.yaw_rad);
  const cv::Scalar mark(60, 230, 60);  // BGR green: apart from the map's blues, greys and reds
  const int side = std::max(1, k);
  for (const Eigen::Vector2d& w : world_points) {
    const double dx = w.x() - view.reference_x_m, dy = w.y() - view.reference_y_m;
    const double fwd = cy * dx + sy * dy, left = -sy * dx + cy * dy;
    const double row = c - fwd / view.resolution_m, col = c - left / view.resolution_m;
    if (!(row >= -0.5 && col >= -0.5 && row < n - 0.5 && col < n - 0.5)) continue;
    const int px = static_cast<int>(std::lround((col + 0.5) * k)) - side / 2;
    const int py = static_cast<int>(std::lround((row + 0.5) * k)) - side / 2;
    cv::rectangle(image, cv::Rect(px, py, side, side), mark, cv::FILLED);
  }
  if (!caption.empty()) {
    const double font = std::max(0.5, image.cols / 1400.0);
    const int thick = std::max(1, image.cols / 700);
    cv::putText(image, caption, cv::Point(8, 8 + static_cast<int>(24 * font)), cv::FONT_HERSHEY_SIMPLEX, font,
                cv::Scalar(0, 0, 0), thick + 2);
    cv::putText(image, caption, cv::Point(8, 8 + static_cast<int>(24 * font)), cv::FONT_HERSHEY_SIMPLEX, font,
                cv::Scalar(255, 255, 255), thick);
  }
  EncodeAtomically(path, ".png", image);
}

void WritePngSideBySide(const fs::path& path, const std::vector<const EgoGrid*>& views,
                        const std::vector<std::string>& captions, const CellStateThresholds& thresholds,
                        const PngStyle& style) {
  if (views.empty() || captions.size() != views.size()) Fail(path, "needs one caption per view");
  std::vector<cv::Mat> tiles;
  for (std::size_t i = 0; i < views.size(); ++i) {
    const cv::Mat map = RenderMapImage(*views[i], thresholds, style);
    const int band = std::max(28, map.rows / 18), gap = 8;
    cv::Mat tile(map.rows + band, map.cols + gap, CV_8UC3, cv::Scalar(255, 255, 255));
    map.copyTo(tile(cv::Rect(0, band, map.cols, map.rows)));
    const double font = std::max(0.5, map.cols / 1000.0);
    cv::putText(tile, captions[i], cv::Point(4, band * 3 / 4), cv::FONT_HERSHEY_SIMPLEX, font, cv::Scalar(0, 0, 0),
                std::max(1, map.cols / 500));
    if (!tiles.empty() && tile.rows != tiles.front().rows) Fail(path, "views of different sizes");
    tiles.push_back(tile);
  }
  cv::Mat row;
  cv::hconcat(tiles, row);
  EncodeAtomically(path, ".png", row);
}

struct MapVideo::Impl {
  fs::path path, tmp;
  double fps = 10.0;
  PngStyle style;
  cv::VideoWriter writer;
  cv::Size size;
  std::size_t frames = 0;
  bool closed = false;
};

MapVideo::MapVideo(const fs::path& path, double fps, const PngStyle& style) : impl_(std::make_unique<Impl>()) {
  if (!(fps > 0.0)) Fail(path, "frame rate must be > 0");
  const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) Fail(path, "cannot write: folder " + dir.string() + " does not exist");
  impl_->path = path;
  impl_->tmp = dir / ("." + path.stem().string() + ".tmp." + UniqueSuffix() + path.extension().string());
  impl_->fps = fps;
  impl_->style = style;
}

MapVideo::~MapVideo() {
  if (!impl_ || impl_->closed) return;
  impl_->writer.release();
  std::error_code ec;
  fs::remove(impl_->tmp, ec);
}

void MapVideo::Add(const EgoGrid& view, const std::string& caption, const CellStateThresholds& thresholds) {
  cv::Mat image = RenderMapImage(view, thresholds, impl_->style);
  // H.264 wants even sides.
  if (image.cols % 2 != 0 || image.rows % 2 != 0)
    cv::copyMakeBorder(image, image, 0, image.rows % 2, 0, image.cols % 2, cv::BORDER_REPLICATE);
  if (!caption.empty()) {
    const double font = std::max(0.5, image.cols / 1100.0);
    const int thick = std::max(1, image.cols / 500);
    cv::putText(image, caption, cv::Point(image.cols / 40, image.rows / 20), cv::FONT_HERSHEY_SIMPLEX, font,
                cv::Scalar(0, 0, 0), thick + 2);
    cv::putText(image, caption, cv::Point(image.cols / 40, image.rows / 20), cv::FONT_HERSHEY_SIMPLEX, font,
                cv::Scalar(255, 255, 255), thick);
  }
  if (impl_->frames == 0) {
    impl_->size = image.size();
    // H.264 where the FFmpeg backend has it, MPEG-4 part 2 otherwise.
    for (const int fourcc :
         {cv::VideoWriter::fourcc('a', 'v', 'c', '1'), cv::VideoWriter::fourcc('m', 'p', '4', 'v')}) {
      if (impl_->writer.open(impl_->tmp.string(), cv::CAP_FFMPEG, fourcc, impl_->fps, impl_->size)) break;
    }
    if (!impl_->writer.isOpened())
      Fail(impl_->path, "OpenCV could not open a video writer (FFmpeg backend, H.264 or MPEG-4)");
  } else if (image.size() != impl_->size) {
    Fail(impl_->path, "frames of a video must all have the same size");
  }
  impl_->writer.write(image);
  ++impl_->frames;
}

void MapVideo::Close() {
  if (impl_->closed) return;
  impl_->closed = true;
  if (impl_->frames == 0) Fail(impl_->path, "no frames to write");
  impl_->writer.release();
  std::error_code ec;
  fs::rename(impl_->tmp, impl_->path, ec);
  if (ec) Fail(impl_->path, "cannot write: " + ec.message());
}

std::size_t MapVideo::frames() const {
  return impl_->frames;
}

}  // namespace parmg
