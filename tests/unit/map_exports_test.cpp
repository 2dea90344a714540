// SPDX-License-Identifier: BSD-3-Clause
// PCD and OctoMap exports of the two-slice cells, read back with PCL's and OctoMap's own readers.
#include "parmg/io/map_exports.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <stdexcept>

#include <gtest/gtest.h>
#include <octomap/AbstractOcTree.h>
#include <octomap/OcTree.h>
#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>

#include "files.hpp"
#include "parmg/core/error.hpp"
#include "parmg/core/rules.hpp"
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

}  // namespace
}  // namespace parmg
