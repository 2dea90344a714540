// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/core/radar_filter.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include <gtest/gtest.h>

namespace parmg {
namespace {

// A detection that passes the devkit's default filters and the 50 m gate.
RadarDetection Good() {
  RadarDetection d;
  d.x_m = 10.0F;
  d.y_m = 2.0F;
  d.invalid_state = 0;
  d.dyn_prop = 1;
  d.ambig_state = 3;
  d.pdh0 = 1;
  return d;
}

TEST(RadarFilter, DefaultsMatchTheNuScenesDevkit) {
  const RadarFilterConfig config;
  EXPECT_TRUE(config.quality_filters_enabled);
  EXPECT_EQ(config.invalid_states, std::vector<int>({0}));
  EXPECT_EQ(config.dyn_props, std::vector<int>({0, 1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(config.ambig_states, std::vector<int>({3}));
  EXPECT_DOUBLE_EQ(config.max_range_m, 50.0);
}

TEST(RadarFilter, EachDefaultTestRejectsForItsOwnReason) {
  const RadarFilter filter{RadarFilterConfig{}};
  EXPECT_EQ(filter.Classify(Good()), RadarRejectReason::kKept);

  RadarDetection d = Good();
  d.invalid_state = 3;
  EXPECT_EQ(filter.Classify(d), RadarRejectReason::kInvalidState);
  d = Good();
  d.dyn_prop = 7;
  EXPECT_EQ(filter.Classify(d), RadarRejectReason::kDynProp);
  d = Good();
  d.ambig_state = 2;
  EXPECT_EQ(filter.Classify(d), RadarRejectReason::kAmbigState);
  d = Good();
  d.rcs_dbsm = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(filter.Classify(d), RadarRejectReason::kNonFinite);
  d = Good();
  d.vx_comp_mps = std::numeric_limits<float>::infinity();
  EXPECT_EQ(filter.Classify(d), RadarRejectReason::kNonFinite);
}

TEST(RadarFilter, RangeGateIsInclusiveOnHypotXY) {
  const RadarFilter filter{RadarFilterConfig{}};
  RadarDetection d = Good();
  d.x_m = 30.0F;
  d.y_m = 40.0F;  // exactly 50 m
  EXPECT_EQ(filter.Classify(d), RadarRejectReason::kKept);
  d.y_m = 40.01F;
  EXPECT_EQ(filter.Classify(d), RadarRejectReason::kRange);
  EXPECT_EQ(filter.ClassifyQuality(d), RadarRejectReason::kKept);
}

TEST(RadarFilter, ListsAreConfigurableAndCanBeDisabled) {
  RadarFilterConfig config;
  config.invalid_states = {0, 3};
  config.dyn_props = {7};
  config.ambig_states = {1, 3};
  RadarDetection d = Good();
  d.invalid_state = 3;
  d.dyn_prop = 7;
  d.ambig_state = 1;
  EXPECT_EQ(RadarFilter(config).Classify(d), RadarRejectReason::kKept);
  d.dyn_prop = 1;
  EXPECT_EQ(RadarFilter(config).Classify(d), RadarRejectReason::kDynProp);

  config.quality_filters_enabled = false;
  d.invalid_state = 12;
  d.ambig_state = 0;
  EXPECT_EQ(RadarFilter(config).Classify(d), RadarRejectReason::kKept);
  d.x_m = std::numeric_limits<float>::quiet_NaN();  // finiteness is never switched off
  EXPECT_EQ(RadarFilter(config).Classify(d), RadarRejectReason::kNonFinite);
}

TEST(RadarFilter, Pdh0FalseAlarmFilter) {
  RadarFilterConfig config;
  config.max_pdh0 = 3;
  RadarDetection d = Good();
  d.pdh0 = 3;
  EXPECT_EQ(RadarFilter(config).Classify(d), RadarRejectReason::kKept);
  d.pdh0 = 6;
  EXPECT_EQ(RadarFilter(config).Classify(d), RadarRejectReason::kPdh0);
}

TEST(RadarFilter, NegativeInt8ValuesAreDistinct) {
  RadarFilterConfig config;
  config.invalid_states = {-1};
  RadarDetection d = Good();
  d.invalid_state = -1;
  EXPECT_EQ(RadarFilter(config).Classify(d), RadarRejectReason::kKept);
  d.invalid_state = 127;
  EXPECT_EQ(RadarFilter(config).Classify(d), RadarRejectReason::kInvalidState);
}

TEST(RadarFilter, ApplyCountsEveryReason) {
  const RadarFilter filter{RadarFilterConfig{}};
  std::vector<RadarDetection> in(6, Good());
  in[1].invalid_state = 4;
  in[2].dyn_prop = 7;
  in[3].ambig_state = 0;
  in[4].x_m = 60.0F;
  in[5].y_m = std::nanf("");
  std::vector<RadarDetection> out(3);  // cleared by Apply
  const RadarFilterStats stats = filter.Apply(in, out);
  EXPECT_EQ(stats.input, 6U);
  EXPECT_EQ(stats.kept, 1U);
  EXPECT_EQ(out.size(), 1U);
  EXPECT_EQ(stats.invalid_state, 1U);
  EXPECT_EQ(stats.dyn_prop, 1U);
  EXPECT_EQ(stats.ambig_state, 1U);
  EXPECT_EQ(stats.out_of_range, 1U);
  EXPECT_EQ(stats.non_finite, 1U);
}

TEST(RadarFilter, BadConfigNamesTheKey) {
  RadarFilterConfig config;
  config.dyn_props = {300};
  try {
    RadarFilter{config};
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("filter.dyn_props"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("300"), std::string::npos) << e.what();
  }
  config = RadarFilterConfig{};
  config.max_range_m = 0.0;
  EXPECT_THROW(RadarFilter{config}, std::invalid_argument);
  config.max_range_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(RadarFilter{config}, std::invalid_argument);
}

}  // namespace
}  // namespace parmg
