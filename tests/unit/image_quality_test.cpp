// SPDX-License-Identifier: BSD-3-Clause
// SSIM and PIQE (parmg/study/image_quality.hpp) on cases small enough to know the answer; the
// comparison with scikit-image and pypiqe is tests/python/test_image_quality.py.
#include "parmg/study/image_quality.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

namespace {

using parmg::study::GrayImage;
using parmg::study::SsimOptions;
using parmg::study::SsimWindow;

GrayImage Make(int rows, int cols, double (*f)(int, int)) {
  GrayImage image{rows, cols, {}};
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) image.pixels.push_back(f(r, c));
  }
  return image;
}

GrayImage Constant(int rows, int cols, double value) {
  return GrayImage{rows, cols, std::vector<double>(static_cast<std::size_t>(rows * cols), value)};
}

double Pattern(int r, int c) {
  return 127.5 + 100.0 * std::sin(0.3 * r) * std::cos(0.21 * c + 0.5 * r);
}

TEST(SsimTest, AnImageWithItselfIsOne) {
  const GrayImage a = Make(40, 33, Pattern);
  EXPECT_NEAR(parmg::study::Ssim(a, a), 1.0, 1e-12);
  EXPECT_NEAR(parmg::study::Ssim(a, a, SsimOptions{255.0, SsimWindow::kUniform7}), 1.0, 1e-12);
}

// Two constant images a and b: no variance anywhere, so SSIM = (2ab + C1) / (a² + b² + C1) at every
// pixel whatever the window.
TEST(SsimTest, ConstantImagesFollowTheLuminanceTerm) {
  const double c1 = (0.01 * 255.0) * (0.01 * 255.0);
  const double expected = (2.0 * 100.0 * 150.0 + c1) / (100.0 * 100.0 + 150.0 * 150.0 + c1);
  for (const SsimWindow w : {SsimWindow::kGaussian, SsimWindow::kUniform7}) {
    EXPECT_NEAR(parmg::study::Ssim(Constant(20, 25, 100.0), Constant(20, 25, 150.0), SsimOptions{255.0, w}), expected,
                1e-12);
  }
}

// Adding a constant d leaves the local variances and covariance alone (the contrast-structure term
// stays 1); only the luminance term (2 μ (μ + d) + C1) / (μ² + (μ + d)² + C1) < 1 remains.
TEST(SsimTest, AConstantShiftLowersItSymmetrically) {
  const GrayImage a = Make(30, 30, Pattern);
  GrayImage b = a;
  for (double& p : b.pixels) p += 20.0;
  const double ab = parmg::study::Ssim(a, b);
  EXPECT_LT(ab, 1.0);
  EXPECT_GT(ab, 0.9);
  EXPECT_DOUBLE_EQ(ab, parmg::study::Ssim(b, a));
}

// b = 2000 − a for a checkerboard a = 1000 ± 1: in every 7×7 window cov(a, b) = −var(a) = −var(b),
// so the contrast-structure term is (C2 − 2v) / (C2 + 2v) and the luminance term, with means
// 1000 ± 1/49 and 1000 ∓ 1/49, is 1 − O(1e-10): with tiny constants (data_range 1e-3) SSIM = −1.
TEST(SsimTest, TheNegativeOfACheckerboardIsMinusOne) {
  const auto checker = [](int r, int c) { return ((r + c) % 2 == 0) ? 1.0 : -1.0; };
  GrayImage a{24, 24, {}};
  GrayImage b{24, 24, {}};
  for (int r = 0; r < 24; ++r) {
    for (int c = 0; c < 24; ++c) {
      a.pixels.push_back(1000.0 + checker(r, c));
      b.pixels.push_back(1000.0 - checker(r, c));
    }
  }
  EXPECT_NEAR(parmg::study::Ssim(a, b, SsimOptions{1e-3, SsimWindow::kUniform7}), -1.0, 1e-6);
  EXPECT_NEAR(parmg::study::Ssim(a, b, SsimOptions{1e-3, SsimWindow::kGaussian}), -1.0, 1e-6);
}

TEST(SsimTest, BadInputsThrow) {
  const GrayImage a = Make(20, 20, Pattern);
  EXPECT_THROW((void)parmg::study::Ssim(a, Make(20, 21, Pattern)), std::invalid_argument);
  EXPECT_THROW((void)parmg::study::Ssim(GrayImage{}, GrayImage{}), std::invalid_argument);
  EXPECT_THROW((void)parmg::study::Ssim(a, a, SsimOptions{0.0}), std::invalid_argument);
  EXPECT_THROW((void)parmg::study::Ssim(a, a, SsimOptions{-1.0}), std::invalid_argument);
  // Smaller than the window: 11 for the Gaussian, 7 for the uniform one.
  EXPECT_THROW((void)parmg::study::Ssim(Make(10, 30, Pattern), Make(10, 30, Pattern)), std::invalid_argument);
  EXPECT_NO_THROW((void)parmg::study::Ssim(Make(10, 30, Pattern), Make(10, 30, Pattern),
                                           SsimOptions{255.0, SsimWindow::kUniform7}));
  GrayImage nan = a;
  nan.pixels[5] = std::nan("");
  EXPECT_THROW((void)parmg::study::Ssim(a, nan), std::invalid_argument);
  GrayImage short_image = a;
  short_image.pixels.pop_back();
  EXPECT_THROW((void)parmg::study::Ssim(short_image, short_image), std::invalid_argument);
}

TEST(ResampleTest, ShrinkingAveragesBlocksAndGrowingRepeats) {
  const GrayImage fine = Make(4, 6, [](int r, int c) { return 10.0 * r + c; });
  const GrayImage coarse = parmg::study::ResampleTo(fine, 2, 3);
  ASSERT_EQ(coarse.rows, 2);
  ASSERT_EQ(coarse.cols, 3);
  // Block (0, 0) holds 0, 1, 10, 11.
  EXPECT_DOUBLE_EQ(coarse.at(0, 0), 5.5);
  EXPECT_DOUBLE_EQ(coarse.at(1, 2), (24.0 + 25.0 + 34.0 + 35.0) / 4.0);
  const GrayImage grown = parmg::study::ResampleTo(coarse, 4, 6);
  EXPECT_DOUBLE_EQ(grown.at(0, 0), 5.5);
  EXPECT_DOUBLE_EQ(grown.at(1, 1), 5.5);
  EXPECT_DOUBLE_EQ(grown.at(3, 5), coarse.at(1, 2));
  EXPECT_DOUBLE_EQ(grown.at(2, 3), coarse.at(1, 1));
  EXPECT_THROW((void)parmg::study::ResampleTo(coarse, 5, 6), std::invalid_argument);  // 2 to 5: not integer
  EXPECT_THROW((void)parmg::study::ResampleTo(coarse, 1, 6), std::invalid_argument);  // mixed
  EXPECT_THROW((void)parmg::study::ResampleTo(coarse, 0, 3), std::invalid_argument);
}

// The coarse cell a fine one takes, by hand: fine cell j of n sits (j - (n - 1) / 2) / ratio coarse
// cells from the common centre.
TEST(NearestOnFinerGridTest, EachFineCellTakesTheCoarseCellNearestItsCentre) {
  const auto row = [](int n) { return Make(1, n, [](int, int c) { return static_cast<double>(c); }); };
  const auto indices = [](const GrayImage& g) {
    std::vector<int> v;
    for (int c = 0; c < g.cols; ++c) v.push_back(static_cast<int>(g.at(0, c)));
    return v;
  };
  // Even: 2 cells (centres at -0.5, +0.5) onto 4 at half the size (-0.75, -0.25, 0.25, 0.75).
  EXPECT_EQ(indices(parmg::study::NearestOnFinerGrid(row(2), 1, 4, 2.0)), (std::vector<int>{0, 0, 1, 1}));
  // Odd: 3 cells onto 5; fine cells 1 and 3 lie on a coarse edge, and go away from the centre.
  EXPECT_EQ(indices(parmg::study::NearestOnFinerGrid(row(3), 1, 5, 2.0)), (std::vector<int>{0, 0, 1, 2, 2}));
  // A 99 m view: 100 cells of 1 m onto 793 of 0.125 m. Fine cell 405 is 9 × 0.125 = 1.125 m past
  // the centre; coarse cell 51's centre is 1.5 m past it, cell 50's 0.5 m: 51 is nearer.
  const GrayImage wide = parmg::study::NearestOnFinerGrid(row(100), 1, 793, 8.0);
  EXPECT_EQ(static_cast<int>(wide.at(0, 405)), 51);
  EXPECT_EQ(static_cast<int>(wide.at(0, 396)), 50);  // the centre, on the edge of 49 and 50: the upper
  EXPECT_EQ(static_cast<int>(wide.at(0, 392)), 49);  // 0.5 m before it: cell 49's centre
  EXPECT_EQ(static_cast<int>(wide.at(0, 400)), 50);  // 0.5 m past it: cell 50's centre
  EXPECT_EQ(static_cast<int>(wide.at(0, 0)), 0);
  EXPECT_EQ(static_cast<int>(wide.at(0, 792)), 99);
  // The same size: itself.
  EXPECT_EQ(indices(parmg::study::NearestOnFinerGrid(row(5), 1, 5, 1.0)), (std::vector<int>{0, 1, 2, 3, 4}));
  EXPECT_THROW((void)parmg::study::NearestOnFinerGrid(row(2), 1, 4, 0.0), std::invalid_argument);
  EXPECT_THROW((void)parmg::study::NearestOnFinerGrid(row(2), 0, 4, 2.0), std::invalid_argument);
}

TEST(MapImageTest, ProbabilityTimes255) {
  parmg::EgoGrid grid;
  grid.size_cells = 2;
  grid.probability = {0.0F, 0.5F, 1.0F, 0.25F};
  const GrayImage image = parmg::study::MapImage(grid);
  ASSERT_EQ(image.rows, 2);
  ASSERT_EQ(image.cols, 2);
  EXPECT_DOUBLE_EQ(image.at(0, 1), 127.5);
  EXPECT_DOUBLE_EQ(image.at(1, 0), 255.0);
  EXPECT_DOUBLE_EQ(image.at(1, 1), 63.75);
  grid.probability.pop_back();
  EXPECT_THROW((void)parmg::study::MapImage(grid), std::invalid_argument);
}

// No block is active in a flat image (its MSCN coefficients are all 0), nor in an all-zero one
// (pypiqe divides by the maximum, 0, and gets NaNs): the score is (0 + 1) / (0 + 1) · 100 = 100.
TEST(PiqeTest, FlatImagesScore100) {
  for (const double value : {0.0, 127.5, 255.0}) {
    const auto result = parmg::study::PiqeDetails(Constant(40, 50, value));
    EXPECT_DOUBLE_EQ(result.score, 100.0) << value;
    EXPECT_EQ(result.active_blocks, 0);
    EXPECT_EQ(result.block_rows, 3);
    EXPECT_EQ(result.block_cols, 4);
    EXPECT_EQ(result.active.size(), 12U);
  }
}

// Scaling an image does not change PIQE (it rescales by the maximum), and a textured image has
// active blocks and a score within [0, 100].
TEST(PiqeTest, ScaleFreeAndBounded) {
  const GrayImage a = Make(64, 80, [](int r, int c) {
    return 128.0 + 120.0 * std::sin(0.9 * r + 0.3 * c) * std::cos(1.3 * c) + ((r * 7 + c * 13) % 11);
  });
  GrayImage half = a;
  for (double& p : half.pixels) p *= 0.5;
  const auto result = parmg::study::PiqeDetails(a);
  EXPECT_GT(result.active_blocks, 0);
  EXPECT_GE(result.score, 0.0);
  EXPECT_LE(result.score, 100.0);
  EXPECT_DOUBLE_EQ(parmg::study::Piqe(half), result.score);
}

TEST(PiqeTest, BadInputsThrow) {
  EXPECT_THROW((void)parmg::study::Piqe(GrayImage{}), std::invalid_argument);
  GrayImage inf = Constant(16, 16, 1.0);
  inf.pixels[3] = INFINITY;
  EXPECT_THROW((void)parmg::study::Piqe(inf), std::invalid_argument);
}

}  // namespace
