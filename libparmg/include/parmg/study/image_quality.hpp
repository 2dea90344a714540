// SPDX-License-Identifier: BSD-3-Clause
#pragma once

// Image quality of occupancy maps for `parmg study` (docs/image-quality.md): SSIM of a map against a
// reference map and PIQE of a map alone, computed as scikit-image 0.25 and pypiqe 1.2 compute them
// (tests/python/test_image_quality.py checks both to 1e-3). OpenCV does the filtering, privately.

#include <cstdint>
#include <vector>

#include "parmg/core/ego_view.hpp"

namespace parmg::study {

/// A grey image of doubles, row-major: pixel (r, c) is pixels[r * cols + c].
struct GrayImage {
  int rows = 0;
  int cols = 0;
  std::vector<double> pixels;

  [[nodiscard]] double at(int row, int col) const {
    return pixels[static_cast<std::size_t>(row) * static_cast<std::size_t>(cols) + static_cast<std::size_t>(col)];
  }
};

/// The one conversion of a map into an image for SSIM and PIQE: pixel = probability × 255 (doubles,
/// not rounded; 0.5, unknown, is 127.5), row 0 the farthest ahead as in the grid. SSIM then takes
/// data_range 255; PIQE rescales by the image's maximum anyway (Piqe()).
[[nodiscard]] GrayImage MapImage(const EgoGrid& grid);

/// Which SSIM window.
enum class SsimWindow {
  /// Wang et al. 2004, what `parmg study` uses: Gaussian weights, σ = 1.5, truncated at 3.5 σ
  /// (11 taps), population (co)variances. skimage: gaussian_weights=True, sigma=1.5,
  /// use_sample_covariance=False.
  kGaussian,
  /// scikit-image's default: a uniform 7×7 window, sample (co)variances (× 49/48).
  kUniform7,
};

struct SsimOptions {
  double data_range = 255.0;  ///< L of Wang et al.: C1 = (K1 L)², C2 = (K2 L)².
  SsimWindow window = SsimWindow::kGaussian;
  double k1 = 0.01;
  double k2 = 0.03;
};

/// The mean SSIM of a against b exactly as skimage.metrics.structural_similarity(a, b,
/// data_range=o.data_range, gaussian_weights=..., sigma=1.5, use_sample_covariance=..., K1, K2)
/// computes it: local means, variances and covariance by the window with mirrored borders
/// (scipy's 'reflect', d c b a | a b c d), the SSIM map, and its mean over the image without a band
/// of half the window's width (5 pixels Gaussian, 3 uniform) on every side. Symmetric in a and b.
/// std::invalid_argument if the sizes differ, an image is smaller than the window (11 or 7 per
/// side), a pixel is not finite, or data_range, k1 or k2 is not positive.
[[nodiscard]] double Ssim(const GrayImage& a, const GrayImage& b, const SsimOptions& options = {});

/// Brings an image to rows × cols for comparing maps of one scene at different resolutions:
/// shrinking (both sides not larger) averages areas (cv::resize INTER_AREA: the exact block mean
/// for integer factors, a 0.125 m map to a 1 m one averages its 8×8 cells); growing by integer
/// factors repeats each pixel (a 1 m cell covers 2×2 0.5 m cells: exact for maps); any other growth,
/// or growing one side while shrinking the other, is std::invalid_argument. Maps of one extent at
/// 1, 0.5, 0.25 and 0.125 m have sizes in power-of-two ratios, so both directions are exact.
[[nodiscard]] GrayImage ResampleTo(const GrayImage& image, int rows, int cols);

/// A coarser map on a finer grid of the same centre: each of the rows × cols fine cells takes the
/// coarse cell whose centre is nearest its own, `ratio` being the coarse cell size over the fine
/// one (> 0). A tie goes to the cell farther from the common centre (at the centre, the upper). Exact for any sizes,
/// odd or even (a 100-cell 1 m map onto a 793-cell 0.125 m one); cells beyond the coarse map's edge take its edge cell.
/// std::invalid_argument if a size is not positive or the ratio is not.
[[nodiscard]] GrayImage NearestOnFinerGrid(const GrayImage& coarse, int rows, int cols, double ratio);

/// PIQE and where it found what (pypiqe's masks, one entry per 16×16 block, row-major over the
/// image padded to multiples of 16).
struct PiqeResult {
  double score = 100.0;                ///< 0 (best) to 100 (worst); 100 when no block is active.
  int active_blocks = 0;               ///< NHSA: blocks whose MSCN variance exceeds 0.1.
  int artifact_blocks = 0;             ///< Active blocks with a noticeable artifact (a flat edge segment).
  int noise_blocks = 0;                ///< Active blocks judged noisy (centre/surround deviation).
  int block_rows = 0;                  ///< ceil(rows / 16)
  int block_cols = 0;                  ///< ceil(cols / 16)
  std::vector<std::uint8_t> active;    ///< block_rows × block_cols, 1 where active
  std::vector<std::uint8_t> artifact;  ///< likewise, noticeable artifacts
  std::vector<std::uint8_t> noise;     ///< likewise, noise
};

/// PIQE (Venkatanath N. et al., NCC 2015) exactly as pypiqe 1.2's piqe(I) computes it for a 2-D
/// float64 array I: pad to multiples of 16 (bottom and right, mirrored with the edge repeated);
/// rescale to round(255 · I / max(I)) (round half to even); MSCN coefficients with a 7×7 Gaussian,
/// σ = 7/6, replicated borders, (I − μ) / (σ + 1); per 16×16 block: active if the sample variance
/// v > 0.1; then a noticeable artifact if any of the 11 six-pixel segments of its four edges has a
/// sample standard deviation below 0.1 (adds 1 − v), noise if √v > 2 β with pypiqe's centre/surround
/// β (adds v); score = (sum + 1) / (active + 1) · 100. A flat image, or one whose maximum is 0, has
/// no active block: 100. pypiqe's quirks are kept (docs/image-quality.md): the surround of the
/// noise criterion leaves out columns 7 and 9 (not 8), the input is rescaled by its maximum (a map
/// whose highest probability is 0.9 scores as if it were 1), and colour is not taken (grey only).
/// std::invalid_argument if the image is empty or a pixel is not finite.
[[nodiscard]] PiqeResult PiqeDetails(const GrayImage& image);

/// PiqeDetails(image).score.
[[nodiscard]] double Piqe(const GrayImage& image);

}  // namespace parmg::study
