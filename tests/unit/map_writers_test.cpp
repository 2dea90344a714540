// SPDX-License-Identifier: BSD-3-Clause
// NPY, ROS map_server PGM + YAML and the PNG for people, read back with independent readers.
#include "parmg/io/map_writers.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "files.hpp"
#include "parmg/core/error.hpp"
#include "temp_dir.hpp"

namespace parmg {
namespace {

namespace fs = std::filesystem;

using test::Slurp;

class MapWriters : public ::testing::Test {
 protected:
  void SetUp() override {
    view_.size_cells = 5;
    view_.resolution_m = 0.5;
    view_.probability.assign(25, 0.5F);
    view_.probability[0] = 0.95F;   // row 0, col 0: ahead-left, occupied
    view_.probability[4] = 0.05F;   // row 0, col 4: ahead-right, empty
    view_.probability[24] = 0.3F;   // behind-right, empty
    view_.probability[12] = 0.52F;  // the reference view: unknown
  }
  const test::TempDir tmp_{"writers"};
  const fs::path dir_ = tmp_.path();
  EgoGrid view_;
};

TEST_F(MapWriters, NpyHeaderIsWhatNumpyWrites) {
  WriteNpy(dir_ / "p.npy", view_);
  const std::string bytes = Slurp(dir_ / "p.npy");
  // numpy 1.x np.save(np.zeros((5, 5), '<f4')) begins with exactly these 128 bytes.
  const std::string numpy_header = std::string("\x93NUMPY\x01\x00v\x00", 10) +
                                   "{'descr': '<f4', 'fortran_order': False, 'shape': (5, 5), }" +
                                   std::string(58, ' ') + "\n";
  ASSERT_EQ(numpy_header.size(), 128U);
  ASSERT_EQ(bytes.size(), 128U + 25U * 4U);
  EXPECT_EQ(bytes.substr(0, 128), numpy_header);
  float first = 0.0F, last = 0.0F;
  std::memcpy(&first, bytes.data() + 128, 4);
  std::memcpy(&last, bytes.data() + 128 + 24 * 4, 4);
  EXPECT_EQ(first, 0.95F);
  EXPECT_EQ(last, 0.3F);
}

TEST_F(MapWriters, RosMapGrayLevelsAndYaml) {
  WriteRosMap(dir_ / "map.pgm", view_);
  const cv::Mat gray = cv::imread((dir_ / "map.pgm").string(), cv::IMREAD_UNCHANGED);  // OpenCV reads it back
  ASSERT_EQ(gray.rows, 5);
  ASSERT_EQ(gray.type(), CV_8UC1);
  EXPECT_EQ(gray.at<std::uint8_t>(0, 0), 13);   // round(255 · 0.05)
  EXPECT_EQ(gray.at<std::uint8_t>(0, 4), 242);  // round(255 · 0.95)
  EXPECT_EQ(gray.at<std::uint8_t>(1, 1), 128);  // round(127.5): unknown
  const std::string yaml = Slurp(dir_ / "map.yaml");
  EXPECT_NE(yaml.find("image: map.pgm\n"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("resolution: 0.5\n"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("origin: [-1.25, -1.25, 0.0]\n"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("occupied_thresh: 0.55\n"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("free_thresh: 0.45\n"), std::string::npos) << yaml;
}

TEST_F(MapWriters, PngColoursTheThreeStatesApartAndDrawsTheVehicle) {
  WritePng(dir_ / "map.png", view_);
  const cv::Mat image = cv::imread((dir_ / "map.png").string(), cv::IMREAD_COLOR);
  ASSERT_EQ(image.rows, 600);  // 5 cells enlarged to 120 px each
  auto at = [&](int row, int col) { return image.at<cv::Vec3b>(row * 120 + 60, col * 120 + 60); };
  const cv::Vec3b occupied = at(0, 0), empty = at(0, 4), unknown = at(1, 1), weak_empty = at(4, 4);
  EXPECT_GT(occupied[2], occupied[0]);  // red over blue
  EXPECT_GT(empty[0], empty[2]);        // blue over red
  EXPECT_EQ(unknown[0], unknown[1]);    // grey
  EXPECT_EQ(unknown[1], unknown[2]);
  EXPECT_NE(empty, weak_empty);  // surer is darker
  EXPECT_LT(empty[1], weak_empty[1]);
  // The vehicle's nose, just ahead of the centre, is drawn in white.
  EXPECT_EQ(image.at<cv::Vec3b>(300 - 0.4 * 4.08 / 2 * 240, 300), cv::Vec3b(255, 255, 255));
}

TEST_F(MapWriters, PointsOverTheMapStandInTheirCells) {
  // 5 cells of 0.5 m enlarged to 120 px; the reference at (10, 20) heading +y (yaw 90°). A point
  // 1 m ahead (world (10, 21)) lies in row 2 - 2 = 0, column 2; one 1 m to the right (world (11, 20))
  // in row 2, column 2 + 2 = 4; one 3 m ahead is outside the view and left out.
  view_.reference_x_m = 10.0, view_.reference_y_m = 20.0, view_.yaw_rad = M_PI / 2.0;
  const std::vector<Eigen::Vector2d> points = {{10.0, 21.0}, {11.0, 20.0}, {10.0, 23.0}};
  WritePngWithPoints(dir_ / "over.png", view_, points, "");
  WritePng(dir_ / "map.png", view_);
  const cv::Mat over = cv::imread((dir_ / "over.png").string(), cv::IMREAD_COLOR);
  const cv::Mat map = cv::imread((dir_ / "map.png").string(), cv::IMREAD_COLOR);
  ASSERT_EQ(over.size(), map.size());
  const cv::Vec3b green(60, 230, 60);
  EXPECT_EQ(over.at<cv::Vec3b>(0 * 120 + 60, 2 * 120 + 60), green);
  EXPECT_EQ(over.at<cv::Vec3b>(2 * 120 + 60, 4 * 120 + 60), green);
  // Elsewhere the picture is the map's: one mark of 120 x 120 pixels per point in the view.
  cv::Mat diff;
  cv::absdiff(over, map, diff);
  EXPECT_LE(cv::countNonZero(diff.reshape(1)), 3 * 2 * 120 * 120);  // three channels a pixel at most
}

TEST_F(MapWriters, AtomicWritesLeaveNothingBehindOnFailure) {
  EXPECT_THROW(WriteNpy(dir_ / "missing" / "p.npy", view_), InputError);
  try {
    WriteNpy(dir_ / "missing" / "p.npy", view_);
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing/p.npy: cannot write: folder"), std::string::npos) << e.what();
  }
  std::ofstream(dir_ / "keep.txt") << "old";
  EXPECT_THROW(WriteFileAtomically(dir_ / "keep.txt",
                                   [](std::ostream& out) {
                                     out << "half";
                                     throw InputError("boom");
                                   }),
               InputError);
  EXPECT_EQ(Slurp(dir_ / "keep.txt"), "old");  // untouched
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir_)) ++files;
  EXPECT_EQ(files, 1U);  // no temporary left
  WriteFileAtomically(dir_ / "keep.txt", [](std::ostream& out) { out << "new"; });
  EXPECT_EQ(Slurp(dir_ / "keep.txt"), "new");
}

std::vector<std::string> Names(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

TEST_F(MapWriters, AStagedFolderReplacesTheOldOneWholeOrNotAtAll) {
  fs::create_directories(dir_ / "scene/frames");
  std::ofstream(dir_ / "scene/old.txt") << "old";
  {
    StagedFolder staged(dir_ / "scene");
    EXPECT_EQ(staged.staging().parent_path(), dir_);
    EXPECT_EQ(staged.staging().filename().string().rfind(".scene.partial.", 0), 0U) << staged.staging();
    std::ofstream(staged.staging() / "new.txt") << "new";
  }  // not committed: gone, the old folder as it was
  EXPECT_EQ(Names(dir_), std::vector<std::string>{"scene"});
  EXPECT_EQ(Names(dir_ / "scene"), (std::vector<std::string>{"frames", "old.txt"}));
  {
    StagedFolder staged(dir_ / "scene");
    std::ofstream(staged.staging() / "new.txt") << "new";
    staged.Commit();
  }
  EXPECT_EQ(Names(dir_), std::vector<std::string>{"scene"});
  EXPECT_EQ(Names(dir_ / "scene"), std::vector<std::string>{"new.txt"});  // nothing of the old one
  StagedFolder first(dir_ / "fresh");
  first.Commit();
  EXPECT_TRUE(fs::is_directory(dir_ / "fresh"));
}

TEST_F(MapWriters, AStagedFolderRemovesWhatDeadProcessesLeftAndOnlyThat) {
  // A child that exits at once: its pid is one no process has (until the system reuses it).
  const pid_t dead = fork();
  if (dead == 0) _exit(0);
  ASSERT_GT(dead, 0);
  waitpid(dead, nullptr, 0);
  const std::string d = std::to_string(dead);
  for (const std::string& name :
       std::vector<std::string>{".scene.partial." + d + ".0", ".scene.old." + d + ".3", ".scene.partial.1.0",
                                ".other.partial." + d + ".0", ".scene.partial.x.0"}) {
    fs::create_directories(dir_ / name / "frames");
  }
  StagedFolder staged(dir_ / "scene");
  // pid 1 runs; another scene's folders and names not of this form are not ours to remove.
  std::vector<std::string> expected = {".other.partial." + d + ".0", ".scene.partial.1.0", ".scene.partial.x.0",
                                       staged.staging().filename().string()};
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(Names(dir_), expected);
}

}  // namespace
}  // namespace parmg

#include <opencv2/videoio.hpp>

namespace parmg {
namespace {

TEST_F(MapWriters, VideoHasEveryFrameAndAppearsOnlyWhenClosed) {
  EgoGrid view;
  view.size_cells = 101;
  view.resolution_m = 0.5;
  view.probability.assign(101 * 101, 0.5F);
  {
    MapVideo video(dir_ / "a.mp4", 10.0);
    for (int k = 0; k < 12; ++k) {
      for (int c = 0; c < 101; ++c)
        view.probability[static_cast<std::size_t>(50 * 101 + c)] = c <= k * 8 ? 0.05F : 0.5F;
      video.Add(view, "frame " + std::to_string(k));
    }
    EXPECT_FALSE(fs::exists(dir_ / "a.mp4"));  // still the temporary file
    video.Close();
    EXPECT_EQ(video.frames(), 12U);
  }
  cv::VideoCapture read((dir_ / "a.mp4").string());
  ASSERT_TRUE(read.isOpened());
  int frames = 0;
  cv::Mat frame;
  while (read.read(frame)) ++frames;
  EXPECT_EQ(frames, 12);
  EXPECT_EQ(frame.cols % 2, 0);
  // Destroyed without Close: nothing is left in the folder.
  {
    MapVideo video(dir_ / "b.mp4", 10.0);
    video.Add(view);
  }
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir_)) files += e.path().filename() != "a.mp4";
  EXPECT_EQ(files, 0U);
  MapVideo empty(dir_ / "c.mp4", 10.0);
  EXPECT_THROW(empty.Close(), InputError);
  EXPECT_THROW(MapVideo(dir_ / "missing" / "d.mp4", 10.0), InputError);
}

}  // namespace
}  // namespace parmg
