// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/io/lidar_bev.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "parmg/core/error.hpp"
#include "parmg/io/map_writers.hpp"

namespace parmg {
namespace {

namespace fs = std::filesystem;

constexpr double kDegToRad = 0.017453292519943295769;

[[noreturn]] void Fail(const fs::path& path, const std::string& what) {
  throw InputError(path.string() + ": " + what);
}

void CheckStyle(const fs::path& path, const LidarBevStyle& s) {
  if (s.pixels < 64 || s.pixels > 8192) Fail(path, "picture side " + std::to_string(s.pixels) + " not in [64, 8192]");
  if (!(s.half_width_m > 0.0) || !std::isfinite(s.half_width_m)) Fail(path, "the half width must be > 0 m");
  if (!(s.max_intensity > 0.0) || !std::isfinite(s.max_intensity)) Fail(path, "the top intensity must be > 0");
  if (!(s.ring_step_m >= 0.0) || !std::isfinite(s.ring_step_m)) Fail(path, "the ring step must be >= 0 m");
}

// Green (weak returns) through yellow and orange to dark red (strong ones), BGR.
cv::Vec3b IntensityColour(double t) {
  struct Stop {
    double t;
    double b, g, r;
  };
  static constexpr Stop kStops[] = {
      {0.0, 40, 150, 0}, {0.4, 0, 200, 220}, {0.6, 0, 140, 255}, {0.8, 0, 20, 215}, {1.0, 20, 0, 110}};
  t = std::clamp(t, 0.0, 1.0);
  std::size_t i = 1;
  while (i + 1 < std::size(kStops) && t > kStops[i].t) ++i;
  const Stop& a = kStops[i - 1];
  const Stop& b = kStops[i];
  const double w = (t - a.t) / (b.t - a.t);
  const auto mix = [w](double u, double v) { return static_cast<uchar>(std::lround(u + (v - u) * w)); };
  return cv::Vec3b(mix(a.b, b.b), mix(a.g, b.g), mix(a.r, b.r));
}

double ScaleOf(double intensity, const LidarBevStyle& s) {
  const double i = std::clamp(intensity, 0.0, s.max_intensity);
  return s.log_intensity ? std::log1p(i) / std::log1p(s.max_intensity) : i / s.max_intensity;
}

void Text(cv::Mat& image, const std::string& text, cv::Point at, double font, int thick,
          const cv::Scalar& ink = cv::Scalar(0, 0, 0)) {
  cv::putText(image, text, at, cv::FONT_HERSHEY_SIMPLEX, font, cv::Scalar(255, 255, 255), thick + 3, cv::LINE_AA);
  cv::putText(image, text, at, cv::FONT_HERSHEY_SIMPLEX, font, ink, thick, cv::LINE_AA);
}

cv::Mat Render(const std::vector<LidarPoint>& points, const LidarBevStyle& s, const std::string& caption) {
  const int n = s.pixels;
  cv::Mat image(n, n, CV_8UC3, cv::Scalar(255, 255, 255));
  const double ppm = n / (2.0 * s.half_width_m);
  const double centre = n / 2.0;
  const double cf = std::cos(s.forward_deg * kDegToRad), sf = std::sin(s.forward_deg * kDegToRad);
  // Sensor frame to pixels: forward up, the vehicle's right to the right.
  const auto pixel = [&](double x, double y) {
    const double forward = x * cf + y * sf;
    const double right = x * sf - y * cf;
    return cv::Point2d(centre + right * ppm, centre - forward * ppm);
  };
  const double font = std::max(0.45, n / 1400.0);
  const int thick = std::max(1, n / 700);

  // Range rings and their labels.
  if (s.ring_step_m > 0.0) {
    for (double r = s.ring_step_m; r < s.half_width_m * 1.42; r += s.ring_step_m) {
      const int radius = static_cast<int>(std::lround(r * ppm));
      cv::circle(image, cv::Point(static_cast<int>(centre), static_cast<int>(centre)), radius,
                 cv::Scalar(205, 205, 205), 1, cv::LINE_AA);
      const cv::Point at(static_cast<int>(centre + radius * 0.7071) + 3,
                         static_cast<int>(centre - radius * 0.7071) - 3);
      if (at.x < n - 40 && at.y > 20) {
        Text(image, std::to_string(static_cast<int>(std::lround(r))) + " m", at, font * 0.8, 1,
             cv::Scalar(120, 120, 120));
      }
    }
  }

  // LiDAR points, the strongest drawn last (on top); radar points after all of them.
  std::vector<std::size_t> order;
  order.reserve(points.size());
  std::size_t radar = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const LidarPoint& p = points[i];
    if (p.ring == kRadarRing) {
      ++radar;
      continue;
    }
    if (p.z < s.min_z_m || p.z > s.max_z_m) continue;
    order.push_back(i);
  }
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return points[a].intensity < points[b].intensity; });
  const int half = std::max(1, s.point_pixels) / 2;
  const int side = std::max(1, s.point_pixels);
  for (const std::size_t i : order) {
    const LidarPoint& p = points[i];
    const cv::Point2d at = pixel(p.x, p.y);
    const int u = static_cast<int>(std::floor(at.x)) - half, v = static_cast<int>(std::floor(at.y)) - half;
    if (u + side <= 0 || v + side <= 0 || u >= n || v >= n) continue;
    const cv::Vec3b colour = IntensityColour(ScaleOf(p.intensity, s));
    for (int dv = std::max(0, -v); dv < side && v + dv < n; ++dv) {
      auto* row = image.ptr<cv::Vec3b>(v + dv);
      for (int du = std::max(0, -u); du < side && u + du < n; ++du) row[u + du] = colour;
    }
  }
  const int mark = std::max(3, s.radar_pixels);
  for (const LidarPoint& p : points) {
    if (p.ring != kRadarRing) continue;
    const cv::Point2d at = pixel(p.x, p.y);
    const cv::Point a(static_cast<int>(std::lround(at.x)) - mark / 2, static_cast<int>(std::lround(at.y)) - mark / 2);
    const cv::Rect box(a, cv::Size(mark, mark));
    cv::rectangle(image, box, cv::Scalar(200, 0, 200), cv::FILLED);
    cv::rectangle(image, box, cv::Scalar(0, 0, 0), 1);
  }

  // The ego vehicle: its outline and a nose, forward up.
  {
    const double hw = s.vehicle_width_m / 2, hl = s.vehicle_length_m / 2, ahead = s.vehicle_ahead_m;
    // Corners in the vehicle's (right, forward) frame, drawn through the same mapping.
    const auto corner = [&](double right, double forward) {
      return cv::Point(static_cast<int>(std::lround(centre + right * ppm)),
                       static_cast<int>(std::lround(centre - forward * ppm)));
    };
    const std::vector<cv::Point> outline = {corner(-hw, ahead - hl), corner(hw, ahead - hl), corner(hw, ahead + hl),
                                            corner(-hw, ahead + hl)};
    cv::polylines(image, outline, true, cv::Scalar(255, 255, 255), thick + 3, cv::LINE_AA);
    cv::polylines(image, outline, true, cv::Scalar(120, 40, 0), thick + 1, cv::LINE_AA);
    const std::vector<cv::Point> nose = {corner(0, ahead + hl), corner(-hw * 0.8, ahead + hl * 0.55),
                                         corner(hw * 0.8, ahead + hl * 0.55)};
    cv::fillConvexPoly(image, nose, cv::Scalar(120, 40, 0), cv::LINE_AA);
  }

  // Caption, counts, legend and colour bar.
  const int line = static_cast<int>(std::lround(30 * font)) + 4;
  if (!caption.empty()) Text(image, caption, cv::Point(8, line), font * 1.1, thick + 1);
  const std::size_t lidar = points.size() - radar;
  std::string counts = std::to_string(lidar) + " LiDAR points";
  if (radar > 0) counts += ", " + std::to_string(radar) + " radar";
  Text(image, counts, cv::Point(8, 2 * line + 4), font * 0.9, thick);
  if (radar > 0) {
    const cv::Rect box(cv::Point(8, 3 * line - 6), cv::Size(mark + 2, mark + 2));
    cv::rectangle(image, box, cv::Scalar(200, 0, 200), cv::FILLED);
    cv::rectangle(image, box, cv::Scalar(0, 0, 0), 1);
    Text(image, "radar (ring -1)", cv::Point(16 + mark, 3 * line + mark / 2), font * 0.8, thick);
  }
  if (s.colour_bar) {
    const int width = n * 2 / 5, height = std::max(8, n / 60);
    const int x0 = n - width - n / 25, y0 = n - n / 25 - height - line;
    for (int u = 0; u < width; ++u) {
      const double t = static_cast<double>(u) / (width - 1);
      cv::line(image, cv::Point(x0 + u, y0), cv::Point(x0 + u, y0 + height), cv::Scalar(IntensityColour(t)), 1);
    }
    cv::rectangle(image, cv::Rect(x0, y0, width, height + 1), cv::Scalar(0, 0, 0), 1);
    std::vector<double> ticks = {0.0, s.max_intensity};
    if (s.log_intensity) {
      for (const double t : {5.0, 20.0, 50.0}) {
        if (t < s.max_intensity * 0.8) ticks.push_back(t);
      }
    } else {
      ticks.push_back(s.max_intensity / 2);
    }
    for (const double t : ticks) {
      const int u = x0 + static_cast<int>(std::lround(ScaleOf(t, s) * (width - 1)));
      cv::line(image, cv::Point(u, y0 + height), cv::Point(u, y0 + height + 4), cv::Scalar(0, 0, 0), 1);
      const std::string label = std::to_string(static_cast<int>(std::lround(t)));
      Text(image, label, cv::Point(u - 4 * static_cast<int>(label.size()), y0 - 4), font * 0.7, 1);
    }
    Text(image, s.intensity_label, cv::Point(x0, y0 + height + line), font * 0.8, thick);
  }
  // A thin frame, so tiles side by side stay apart.
  cv::rectangle(image, cv::Rect(0, 0, n, n), cv::Scalar(160, 160, 160), 1);
  return image;
}

void Encode(const fs::path& path, const cv::Mat& image) {
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", image, bytes)) Fail(path, "OpenCV could not encode the image");
  WriteFileAtomically(path, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  });
}

}  // namespace

void WriteLidarBevPng(const fs::path& path, const std::vector<LidarPoint>& points, const LidarBevStyle& style) {
  CheckStyle(path, style);
  Encode(path, Render(points, style, style.caption));
}

void WriteLidarBevMontage(const fs::path& path, const std::vector<const std::vector<LidarPoint>*>& clouds,
                          const std::vector<std::string>& captions, const LidarBevStyle& style) {
  CheckStyle(path, style);
  if (clouds.empty() || captions.size() != clouds.size()) Fail(path, "needs one caption per cloud");
  if (clouds.size() > 16) Fail(path, "at most 16 clouds side by side");
  std::vector<cv::Mat> tiles;
  for (std::size_t i = 0; i < clouds.size(); ++i) {
    if (clouds[i] == nullptr) Fail(path, "cloud " + std::to_string(i) + " is missing");
    tiles.push_back(Render(*clouds[i], style, captions[i]));
  }
  cv::Mat row;
  cv::hconcat(tiles, row);
  Encode(path, row);
}

}  // namespace parmg
