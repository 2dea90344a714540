// SPDX-License-Identifier: BSD-3-Clause
// Bird's-eye pictures of LiDAR sweeps (parmg/io/lidar_bev.hpp), read back with OpenCV.
#include "parmg/io/lidar_bev.hpp"

#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "parmg/core/error.hpp"
#include "temp_dir.hpp"

namespace parmg {
namespace {

namespace fs = std::filesystem;

LidarPoint Point(float x, float y, float intensity, float ring = 5.0F) {
  LidarPoint p;
  p.x = x;
  p.y = y;
  p.z = -1.0F;
  p.intensity = intensity;
  p.ring = ring;
  return p;
}

bool White(const cv::Vec3b& c) {
  return c[0] == 255 && c[1] == 255 && c[2] == 255;
}

// nuScenes's LIDAR_TOP: x to the right, y forward, so by default +y is up and +x to the right;
// strong returns are dark red, weak ones green, radar points magenta marks.
TEST(LidarBev, DrawsForwardUpIntensitiesAsColoursAndRadarAsMarks) {
  const test::TempDir tmp("bev");
  LidarBevStyle style;
  style.pixels = 400;
  style.half_width_m = 40.0;  // 5 px a metre, the sensor at (200, 200)
  style.ring_step_m = 0.0;
  style.colour_bar = false;
  style.point_pixels = 3;
  const std::vector<LidarPoint> points = {Point(0.0F, 30.0F, 255.0F), Point(30.0F, 0.0F, 0.0F),
                                          Point(-30.0F, -30.0F, 0.0F, kRadarRing)};
  const fs::path png = tmp / "bev.png";
  WriteLidarBevPng(png, points, style);
  const cv::Mat image = cv::imread(png.string(), cv::IMREAD_COLOR);
  ASSERT_EQ(image.rows, 400);
  ASSERT_EQ(image.cols, 400);
  const cv::Vec3b ahead = image.at<cv::Vec3b>(200 - 150, 200);  // 30 m forward: up
  const cv::Vec3b right = image.at<cv::Vec3b>(200, 200 + 150);  // 30 m to the right
  const cv::Vec3b radar = image.at<cv::Vec3b>(200 + 150, 200 - 150);
  EXPECT_GT(ahead[2], 80);  // dark red (BGR)
  EXPECT_LT(ahead[1], 40);
  EXPECT_GT(right[1], 120);  // green
  EXPECT_LT(right[2], 40);
  EXPECT_GT(radar[0], 150);  // magenta
  EXPECT_GT(radar[2], 150);
  EXPECT_LT(radar[1], 40);
  // Nothing where no point is (left, behind), and the ego outline about the sensor.
  EXPECT_TRUE(White(image.at<cv::Vec3b>(200, 200 - 150)));
  EXPECT_TRUE(White(image.at<cv::Vec3b>(200 + 150, 200)));
  EXPECT_FALSE(White(image.at<cv::Vec3b>(200 - static_cast<int>((0.35 + 2.04) * 5), 200)));  // the nose

  // Turned: forward along +x, so the point at x = 30 is up.
  style.forward_deg = 0.0;
  WriteLidarBevPng(png, points, style);
  const cv::Mat turned = cv::imread(png.string(), cv::IMREAD_COLOR);
  EXPECT_GT(turned.at<cv::Vec3b>(50, 200)[1], 120);
  EXPECT_TRUE(White(turned.at<cv::Vec3b>(200, 200 + 150)));
}

TEST(LidarBev, AMontageHasATilePerCloudAndRefusesMissingCaptions) {
  const test::TempDir tmp("bev_montage");
  LidarBevStyle style;
  style.pixels = 300;
  const std::vector<LidarPoint> a = {Point(1.0F, 10.0F, 20.0F)}, b;
  const fs::path png = tmp / "m.png";
  WriteLidarBevMontage(png, {&a, &b, &a}, {"clear", "beta 0.05", "beta 0.1"}, style);
  const cv::Mat image = cv::imread(png.string(), cv::IMREAD_COLOR);
  EXPECT_EQ(image.rows, 300);
  EXPECT_EQ(image.cols, 900);
  try {
    WriteLidarBevMontage(tmp / "bad.png", {&a, &b}, {"one"}, style);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind((tmp / "bad.png").string() + ": ", 0), 0U) << e.what();
  }
  EXPECT_FALSE(fs::exists(tmp / "bad.png"));
  style.pixels = 10;
  EXPECT_THROW(WriteLidarBevPng(tmp / "small.png", a, style), InputError);
}

}  // namespace
}  // namespace parmg
