// SPDX-License-Identifier: BSD-3-Clause
// PCD, OctoMap and MRPT exports of the accumulated map, read back with PCL's, OctoMap's and MRPT's
// own readers.
#include "parmg/io/map_exports.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <stdexcept>

#include <gtest/gtest.h>
#include <mrpt/io/CFileGZInputStream.h>
#include <mrpt/maps/COccupancyGridMap2D.h>
#include <mrpt/serialization/CArchive.h>
#include <octomap/AbstractOcTree.h>
#include <octomap/OcTree.h>
#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>

#include "files.hpp"
#include "parmg/core/error.hpp"
#include "parmg/core/rules.hpp"
#include "parmg/io/config_file.hpp"
#include "parmg/pipeline/scene_run.hpp"
#include "temp_dir.hpp"

namespace parmg {
namespace {

namespace fs = std::filesystem;

class MapExports : public ::testing::Test {
 protected:
  void SetUp() override {
    // A 10-cell window at 0.25 m: a wall of three occupied cells, two free cells, the rest unknown.
    layers_ = std::make_unique<ScrollingLayers>(0.25, 10);
    layers_->CenterOnCell(40, -8);
    for (const std::int64_t gy : {-8, -7, -6}) layers_->static_layer()[layers_->Slot(42, gy)] = 3.0F;
    layers_->static_layer()[layers_->Slot(38, -8)] = -2.0F;
    layers_->static_layer()[layers_->Slot(39, -8)] = -0.1F;  // p = 0.475: unknown, left out
    layers_->static_layer()[layers_->Slot(40, -9)] = -1.0F;
    TwoSliceWorldCells(*layers_, 1.56F, CellStateThresholds{}, cells_);
  }
  const test::TempDir tmp_{"exports"};
  const fs::path dir_ = tmp_.path();
  std::unique_ptr<ScrollingLayers> layers_;
  std::vector<SlicePoint> cells_;
};

TEST_F(MapExports, WorldCellsAreVoxelCentres) {
  ASSERT_EQ(cells_.size(), 5U);  // 3 occupied + 2 free; the p = 0.475 cell is unknown
  int occupied = 0;
  for (const SlicePoint& c : cells_) {
    EXPECT_FLOAT_EQ(std::fmod(c.x_m / 0.25F + 1000.0F, 1.0F), 0.5F);  // (g + 0.5)·res
    occupied += c.z_m == 1.56F;
  }
  EXPECT_EQ(occupied, 3);
}

TEST_F(MapExports, PcdReadsBackWithPcl) {
  WriteSlicesPcd(dir_ / "cells.pcd", cells_);
  pcl::PCLPointCloud2 cloud;
  ASSERT_EQ(pcl::io::loadPCDFile((dir_ / "cells.pcd").string(), cloud), 0);
  EXPECT_EQ(cloud.width * cloud.height, 5U);
  ASSERT_EQ(cloud.fields.size(), 4U);
  EXPECT_EQ(cloud.fields[3].name, "probability");
  float first[4];
  std::memcpy(first, cloud.data.data(), sizeof first);
  EXPECT_FLOAT_EQ(first[0], cells_[0].x_m);
  EXPECT_FLOAT_EQ(first[3], cells_[0].probability);
  // Binary, as the issue asks (PCL's writer with DATA binary).
  EXPECT_NE(test::Slurp(dir_ / "cells.pcd").find("DATA binary\n"), std::string::npos);
}

TEST_F(MapExports, OctoMapReadsBackWithOctoMap) {
  WriteOctoMap(dir_ / "map.bt", cells_, 0.25, 7.0F);
  WriteOctoMap(dir_ / "map.ot", cells_, 0.25, 7.0F);
  octomap::OcTree bt((dir_ / "map.bt").string());
  EXPECT_DOUBLE_EQ(bt.getResolution(), 0.25);
  EXPECT_EQ(bt.getNumLeafNodes(), 5U);
  std::unique_ptr<octomap::AbstractOcTree> any(octomap::AbstractOcTree::read((dir_ / "map.ot").string()));
  ASSERT_TRUE(any);
  auto* ot = dynamic_cast<octomap::OcTree*>(any.get());
  ASSERT_NE(ot, nullptr);
  for (const SlicePoint& c : cells_) {
    const octomap::OcTreeNode* node_bt = bt.search(c.x_m, c.y_m, c.z_m);
    const octomap::OcTreeNode* node_ot = ot->search(c.x_m, c.y_m, c.z_m);
    ASSERT_NE(node_bt, nullptr);
    ASSERT_NE(node_ot, nullptr);
    EXPECT_EQ(bt.isNodeOccupied(node_bt), c.probability > 0.55F);
    EXPECT_NEAR(node_ot->getOccupancy(), c.probability, 1e-5);  // .ot keeps the probability
    // The voxel's centre is the cell's centre.
    const octomap::point3d centre = bt.keyToCoord(bt.coordToKey(c.x_m, c.y_m, c.z_m));
    EXPECT_NEAR(centre.x(), c.x_m, 1e-5);
    EXPECT_NEAR(centre.y(), c.y_m, 1e-5);
  }
  // The unknown cell (39, -8) is in neither slice.
  EXPECT_EQ(bt.search(9.875, -1.875, 0.0), nullptr);
  EXPECT_EQ(bt.search(9.875, -1.875, 1.56), nullptr);
}

TEST_F(MapExports, UnwritableFolderIsAnError) {
  EXPECT_THROW(WriteSlicesPcd(dir_ / "no" / "cells.pcd", cells_), InputError);
  EXPECT_THROW(WriteOctoMap(dir_ / "no" / "map.bt", cells_, 0.25, 7.0F), InputError);
  EXPECT_THROW(WriteMrptGridMap(dir_ / "no" / "map.gridmap.gz", *layers_), InputError);
  EXPECT_THROW(WriteOctoMap(dir_ / "map.ot", cells_, 0.25, 0.0F), std::invalid_argument);
  EXPECT_FALSE(fs::exists(dir_ / "map.ot"));
}

// A row of cells at the given static log-odds, one per cell of a 24-cell window at 0.25 m.
class OtValues : public ::testing::Test {
 protected:
  void Set(const std::vector<float>& log_odds) {
    layers_ = std::make_unique<ScrollingLayers>(0.25, 24);
    layers_->CenterOnCell(-100, 37);
    for (std::size_t i = 0; i < log_odds.size(); ++i)
      layers_->static_layer()[layers_->Slot(layers_->origin_x() + static_cast<std::int64_t>(i), 40)] = log_odds[i];
    TwoSliceWorldCells(*layers_, 1.56F, CellStateThresholds{}, cells_);
    ASSERT_EQ(cells_.size(), log_odds.size());  // all known; in the order of the row
  }
  // The probabilities the .ot written with 'limit' holds at the cells, by OctoMap's own reader.
  std::vector<double> ReadBack(float limit) {
    WriteOctoMap(dir_ / "map.ot", cells_, 0.25, limit);
    std::unique_ptr<octomap::AbstractOcTree> any(octomap::AbstractOcTree::read((dir_ / "map.ot").string()));
    auto* tree = dynamic_cast<octomap::OcTree*>(any.get());
    EXPECT_NE(tree, nullptr);
    std::vector<double> p;
    for (const SlicePoint& c : cells_) {
      const octomap::OcTreeNode* node = tree ? tree->search(c.x_m, c.y_m, c.z_m) : nullptr;
      EXPECT_NE(node, nullptr) << c.x_m;
      p.push_back(node ? node->getOccupancy() : -1.0);
    }
    return p;
  }
  const test::TempDir tmp_{"ot_values"};
  const fs::path dir_ = tmp_.path();
  std::unique_ptr<ScrollingLayers> layers_;
  std::vector<SlicePoint> cells_;
};

// OctoMap's default clamping (p 0.1192 / 0.971) would clip every converged cell: the .ot holds the
// map's values up to the map's limit, and values beyond it at the limit.
TEST_F(OtValues, OtKeepsEveryValueUpToTheMapsLimit) {
  const std::vector<float> l = {-7.0F, -6.999F, -6.5F, -5.0F,  -3.0F, -2.1F, -1.0F, -0.5F,  0.5F,  1.0F, 2.2F,
                                3.6F,  5.0F,    6.5F,  6.999F, 7.0F,  -7.5F, -9.0F, -30.0F, 7.01F, 8.0F, 12.0F};
  ASSERT_NO_FATAL_FAILURE(Set(l));
  const std::vector<double> p = ReadBack(7.0F);
  ASSERT_EQ(p.size(), l.size());
  for (std::size_t i = 0; i < l.size(); ++i) {
    const double clamped = std::min(std::max(static_cast<double>(l[i]), -7.0), 7.0);
    EXPECT_NEAR(p[i], Probability(clamped), 1e-6) << "log-odds " << l[i];
    if (std::abs(l[i]) <= 7.0F) {
      EXPECT_NEAR(p[i], cells_[i].probability, 1e-6) << "log-odds " << l[i];
    }
  }
  EXPECT_NEAR(p[0], 9.1105e-4, 1e-7);  // exactly -7 and +7: p = 1 / (1 + e^±7)
  EXPECT_NEAR(p[15], 0.9990889, 1e-7);
}

TEST_F(OtValues, TheLimitIsTheOneGiven) {
  ASSERT_NO_FATAL_FAILURE(Set({-6.0F, -4.0F, -2.0F, 2.0F, 4.0F, 6.0F}));
  const std::vector<double> p = ReadBack(4.0F);
  const double expected[] = {-4.0, -4.0, -2.0, 2.0, 4.0, 4.0};
  for (std::size_t i = 0; i < p.size(); ++i) EXPECT_NEAR(p[i], Probability(expected[i]), 1e-6) << i;
}

// The world-frame map as MRPT's COccupancyGridMap2D, read back by MRPT: same origin, resolution
// and size, every cell within MRPT's quantisation of our shown log-odds.
TEST(MrptGridMap, LoadsInMrptWithOurCellsAndValues) {
  const test::TempDir tmp{"mrpt_grid"};
  ScrollingLayers layers(0.125, 40);
  layers.CenterOnCell(1234, -567);
  const std::int64_t ox = layers.origin_x(), oy = layers.origin_y();
  // Log-odds from -9 to 9 in steps of about 0.011 over the 1600 cells of the window, a few
  // unknown, one dynamic cell that shows and one that does not.
  for (std::int64_t i = 0; i < 1600; ++i) {
    const float l = i % 97 == 0 ? 0.0F : -9.0F + 18.0F * static_cast<float>(i) / 1599.0F;
    layers.static_layer()[layers.Slot(ox + i % 40, oy + i / 40)] = l;
  }
  const std::size_t shows = layers.Slot(ox + 3, oy + 5), hidden = layers.Slot(ox + 4, oy + 5);
  layers.static_layer()[shows] = -1.0F;
  layers.static_layer()[hidden] = 5.0F;
  for (const std::size_t s : {shows, hidden}) {
    layers.SetDynamic(s, 2.0F);
    layers.ActivateDynamic(s);
  }
  WriteMrptGridMap(tmp.path() / "map.gridmap.gz", layers);

  using Grid = mrpt::maps::COccupancyGridMap2D;
  Grid grid;
  mrpt::io::CFileGZInputStream in((tmp.path() / "map.gridmap.gz").string());
  mrpt::serialization::archiveFrom(in) >> grid;
  EXPECT_FLOAT_EQ(grid.getResolution(), 0.125F);
  ASSERT_EQ(grid.getSizeX(), 40U);
  ASSERT_EQ(grid.getSizeY(), 40U);
  EXPECT_FLOAT_EQ(grid.getXMin(), static_cast<float>(ox) * 0.125F);
  EXPECT_FLOAT_EQ(grid.getYMin(), static_cast<float>(oy) * 0.125F);
  // MRPT's quantisation, from its own table: cell k holds log-odds k·step; half a step either way,
  // plus the float rounding of the probability MRPT hands out.
  const double step = Logit(Grid::l2p(1)) - Logit(Grid::l2p(0));
  const double l_max = Logit(Grid::l2p(Grid::OCCGRID_CELLTYPE_MAX));
  EXPECT_NEAR(step, 1.0 / 16.0, 1e-5);
  EXPECT_GT(l_max, 7.0);  // the map's ±7 fits
  int unknown = 0;
  for (std::int64_t cy = 0; cy < 40; ++cy) {
    for (std::int64_t cx = 0; cx < 40; ++cx) {
      const std::size_t slot = layers.Slot(ox + cx, oy + cy);
      const double ours = ShownLogOdds(layers.static_layer()[slot], layers.dynamic_layer()[slot]);
      // The cell's centre in the world frame is the same cell in MRPT.
      const double x = (static_cast<double>(ox + cx) + 0.5) * 0.125, y = (static_cast<double>(oy + cy) + 0.5) * 0.125;
      ASSERT_EQ(grid.x2idx(x), cx);
      ASSERT_EQ(grid.y2idx(y), cy);
      EXPECT_NEAR(grid.idx2x(static_cast<std::size_t>(cx)), x, 1e-4);
      const double p = grid.getPos(static_cast<float>(x), static_cast<float>(y));
      if (ours == 0.0) {
        EXPECT_EQ(p, 0.5) << cx << "," << cy;
        ++unknown;
        continue;
      }
      const double slack = std::numeric_limits<float>::epsilon() / (p * (1.0 - p));
      EXPECT_NEAR(Logit(p), std::min(std::max(ours, -l_max), l_max), step / 2 + slack)
          << "cell " << cx << "," << cy << " log-odds " << ours;
    }
  }
  EXPECT_EQ(unknown, 17);                                 // i % 97 == 0
  EXPECT_NEAR(Logit(grid.getCell(3, 5)), 2.0, step / 2);  // the dynamic value shows
  EXPECT_NEAR(Logit(grid.getCell(4, 5)), 5.0, step / 2);  // the static one does
}

// A whole run at a resolution that is not a power of two: every final.pcd point finds its
// probability in MRPT's grid at its world position, within MRPT's quantisation.
TEST(MrptGridMap, ARunsGridMapHoldsWhatItsPcdHolds) {
  const test::TempDir out{"mrpt_run"};
  const fs::path street = fs::path(PARMG_FIXTURES_DIR) / "sequence_street";
  const ConfigFile config =
      LoadConfigFile(fs::path(PARMG_FIXTURES_DIR) / "../../config/nuscenes.yaml", {"grid.resolution_m=0.1"});
  const pipeline::SceneInput input = pipeline::FromSequence(street);
  pipeline::SceneRunOptions options;
  options.input_path = street.string();
  pipeline::RunScene(input, config, MakeSensorModel(config.model), out.path(), options, {});

  pcl::PCLPointCloud2 cloud;
  ASSERT_EQ(pcl::io::loadPCDFile((out.path() / "final.pcd").string(), cloud), 0);
  std::vector<SlicePoint> points(cloud.width * cloud.height);
  ASSERT_EQ(cloud.data.size(), points.size() * sizeof(SlicePoint));
  std::memcpy(points.data(), cloud.data.data(), cloud.data.size());
  ASSERT_GT(points.size(), 1000U);

  using Grid = mrpt::maps::COccupancyGridMap2D;
  Grid grid;
  mrpt::io::CFileGZInputStream in((out.path() / "final.gridmap.gz").string());
  mrpt::serialization::archiveFrom(in) >> grid;
  EXPECT_FLOAT_EQ(grid.getResolution(), 0.1F);
  const double step = Logit(Grid::l2p(1)) - Logit(Grid::l2p(0));
  std::size_t known = 0;
  for (const auto cell : grid.getRawMap()) known += cell != 0 ? 1 : 0;
  EXPECT_GE(known, points.size());  // every exported point is known (|log-odds| >= 0.2), and more
  for (const SlicePoint& c : points) {
    // The point is the cell's centre: MRPT's cell there has it as its centre too.
    const int cx = grid.x2idx(c.x_m), cy = grid.y2idx(c.y_m);
    ASSERT_NEAR(grid.idx2x(static_cast<std::size_t>(cx)), c.x_m, 1e-4);
    ASSERT_NEAR(grid.idx2y(static_cast<std::size_t>(cy)), c.y_m, 1e-4);
    const double p = grid.getCell(cx, cy);
    const double slack = std::numeric_limits<float>::epsilon() / (p * (1.0 - p)) + 2e-3;  // + the float logistic
    ASSERT_NEAR(Logit(p), Logit(c.probability), step / 2 + slack) << c.x_m << ", " << c.y_m;
  }
}

}  // namespace
}  // namespace parmg
