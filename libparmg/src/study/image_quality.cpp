// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/study/image_quality.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace parmg::study {

namespace {

void CheckImage(const GrayImage& image, const char* what) {
  if (image.rows <= 0 || image.cols <= 0) {
    throw std::invalid_argument(std::string(what) + ": the image is empty (" + std::to_string(image.rows) + "×" +
                                std::to_string(image.cols) + ")");
  }
  if (image.pixels.size() != static_cast<std::size_t>(image.rows) * static_cast<std::size_t>(image.cols)) {
    throw std::invalid_argument(std::string(what) + ": " + std::to_string(image.pixels.size()) + " pixels for " +
                                std::to_string(image.rows) + "×" + std::to_string(image.cols));
  }
  for (const double p : image.pixels) {
    if (!std::isfinite(p)) throw std::invalid_argument(std::string(what) + ": a pixel is not finite");
  }
}

cv::Mat ToMat(const GrayImage& image) {
  cv::Mat m(image.rows, image.cols, CV_64F);
  std::copy(image.pixels.begin(), image.pixels.end(), m.ptr<double>());
  return m;
}

GrayImage FromMat(const cv::Mat& m) {
  GrayImage out{m.rows, m.cols, {}};
  out.pixels.resize(static_cast<std::size_t>(m.rows) * static_cast<std::size_t>(m.cols));
  for (int r = 0; r < m.rows; ++r) {
    const double* row = m.ptr<double>(r);
    std::copy(row, row + m.cols, out.pixels.begin() + static_cast<std::ptrdiff_t>(r) * m.cols);
  }
  return out;
}

// Sample variance (ddof = 1) and mean of n values, two passes as NumPy does.
double SampleVariance(const double* v, int n, int stride) {
  double sum = 0.0;
  for (int i = 0; i < n; ++i) sum += v[i * stride];
  const double mean = sum / n;
  double ss = 0.0;
  for (int i = 0; i < n; ++i) {
    const double d = v[i * stride] - mean;
    ss += d * d;
  }
  return ss / (n - 1);
}

}  // namespace

GrayImage MapImage(const EgoGrid& grid) {
  if (grid.size_cells <= 0 || grid.probability.size() != static_cast<std::size_t>(grid.size_cells * grid.size_cells)) {
    throw std::invalid_argument("MapImage: the grid has " + std::to_string(grid.probability.size()) +
                                " probabilities for " + std::to_string(grid.size_cells) + " cells per side");
  }
  GrayImage out{static_cast<int>(grid.size_cells), static_cast<int>(grid.size_cells), {}};
  out.pixels.reserve(grid.probability.size());
  for (const float p : grid.probability) out.pixels.push_back(static_cast<double>(p) * 255.0);
  return out;
}

double Ssim(const GrayImage& a, const GrayImage& b, const SsimOptions& options) {
  CheckImage(a, "Ssim");
  CheckImage(b, "Ssim");
  if (a.rows != b.rows || a.cols != b.cols) {
    throw std::invalid_argument("Ssim: the images differ in size (" + std::to_string(a.rows) + "×" +
                                std::to_string(a.cols) + " and " + std::to_string(b.rows) + "×" +
                                std::to_string(b.cols) + ")");
  }
  if (!(options.data_range > 0.0) || !std::isfinite(options.data_range)) {
    throw std::invalid_argument("Ssim: data_range must be positive, not " + std::to_string(options.data_range));
  }
  if (!(options.k1 > 0.0) || !(options.k2 > 0.0)) {
    throw std::invalid_argument("Ssim: K1 and K2 must be positive");
  }
  const bool gaussian = options.window == SsimWindow::kGaussian;
  // skimage: radius int(3.5 σ + 0.5) = 5 for σ = 1.5, as scipy.ndimage truncates its Gaussian.
  const int win = gaussian ? 11 : 7;
  if (a.rows < win || a.cols < win) {
    throw std::invalid_argument("Ssim: the images (" + std::to_string(a.rows) + "×" + std::to_string(a.cols) +
                                ") are smaller than the " + std::to_string(win) + "×" + std::to_string(win) +
                                " window");
  }
  const cv::Mat x = ToMat(a);
  const cv::Mat y = ToMat(b);
  // scipy's mode 'reflect' (d c b a | a b c d) is OpenCV's BORDER_REFLECT.
  const cv::Mat kernel = gaussian ? cv::getGaussianKernel(win, 1.5, CV_64F) : cv::Mat(win, 1, CV_64F, 1.0 / win);
  const auto filter = [&](const cv::Mat& in) {
    cv::Mat out;
    cv::sepFilter2D(in, out, CV_64F, kernel, kernel, cv::Point(-1, -1), 0.0, cv::BORDER_REFLECT);
    return out;
  };
  const cv::Mat ux = filter(x);
  const cv::Mat uy = filter(y);
  const cv::Mat uxx = filter(x.mul(x));
  const cv::Mat uyy = filter(y.mul(y));
  const cv::Mat uxy = filter(x.mul(y));
  const double np = static_cast<double>(win) * win;
  const double cov_norm = gaussian ? 1.0 : np / (np - 1.0);
  const double c1 = (options.k1 * options.data_range) * (options.k1 * options.data_range);
  const double c2 = (options.k2 * options.data_range) * (options.k2 * options.data_range);
  const int pad = (win - 1) / 2;
  double sum = 0.0;
  for (int r = pad; r < a.rows - pad; ++r) {
    const double* pux = ux.ptr<double>(r);
    const double* puy = uy.ptr<double>(r);
    const double* puxx = uxx.ptr<double>(r);
    const double* puyy = uyy.ptr<double>(r);
    const double* puxy = uxy.ptr<double>(r);
    double row_sum = 0.0;
    for (int c = pad; c < a.cols - pad; ++c) {
      const double mx = pux[c];
      const double my = puy[c];
      const double vx = cov_norm * (puxx[c] - mx * mx);
      const double vy = cov_norm * (puyy[c] - my * my);
      const double vxy = cov_norm * (puxy[c] - mx * my);
      const double a1 = 2.0 * mx * my + c1;
      const double a2 = 2.0 * vxy + c2;
      const double b1 = mx * mx + my * my + c1;
      const double b2 = vx + vy + c2;
      row_sum += (a1 * a2) / (b1 * b2);
    }
    sum += row_sum;
  }
  return sum / (static_cast<double>(a.rows - 2 * pad) * static_cast<double>(a.cols - 2 * pad));
}

GrayImage ResampleTo(const GrayImage& image, int rows, int cols) {
  CheckImage(image, "ResampleTo");
  if (rows <= 0 || cols <= 0) {
    throw std::invalid_argument("ResampleTo: the target size " + std::to_string(rows) + "×" + std::to_string(cols) +
                                " is empty");
  }
  if (rows == image.rows && cols == image.cols) return image;
  if (rows <= image.rows && cols <= image.cols) {
    cv::Mat out;
    cv::resize(ToMat(image), out, cv::Size(cols, rows), 0.0, 0.0, cv::INTER_AREA);
    return FromMat(out);
  }
  if (rows >= image.rows && cols >= image.cols && rows % image.rows == 0 && cols % image.cols == 0) {
    const int fr = rows / image.rows;
    const int fc = cols / image.cols;
    GrayImage out{rows, cols, std::vector<double>(static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols))};
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < cols; ++c) {
        out.pixels[static_cast<std::size_t>(r) * static_cast<std::size_t>(cols) + static_cast<std::size_t>(c)] =
            image.at(r / fr, c / fc);
      }
    }
    return out;
  }
  throw std::invalid_argument("ResampleTo: " + std::to_string(image.rows) + "×" + std::to_string(image.cols) + " to " +
                              std::to_string(rows) + "×" + std::to_string(cols) +
                              " is neither a shrink nor a growth by integer factors");
}

GrayImage NearestOnFinerGrid(const GrayImage& coarse, int rows, int cols, double ratio) {
  CheckImage(coarse, "NearestOnFinerGrid");
  if (rows <= 0 || cols <= 0 || !(ratio > 0.0) || !std::isfinite(ratio)) {
    throw std::invalid_argument("NearestOnFinerGrid: " + std::to_string(rows) + "×" + std::to_string(cols) +
                                " cells at a ratio of " + std::to_string(ratio));
  }
  // The fine cell j's centre in coarse cells, from the common centre; rounded to the nearest
  // index, a tie away from the centre (floor(v + 0.5) above it, ceil(v - 0.5) below).
  const auto index = [ratio](int j, int fine_n, int coarse_n) {
    const double centre_f = (fine_n - 1) / 2.0, centre_c = (coarse_n - 1) / 2.0;
    const double v = centre_c + (j - centre_f) / ratio;
    const double i = v >= centre_c ? std::floor(v + 0.5) : std::ceil(v - 0.5);
    return static_cast<int>(std::clamp(i, 0.0, static_cast<double>(coarse_n - 1)));
  };
  GrayImage fine;
  fine.rows = rows;
  fine.cols = cols;
  fine.pixels.resize(static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols));
  for (int r = 0; r < rows; ++r) {
    const int cr = index(r, rows, coarse.rows);
    for (int c = 0; c < cols; ++c) {
      fine.pixels[static_cast<std::size_t>(r) * static_cast<std::size_t>(cols) + static_cast<std::size_t>(c)] =
          coarse.at(cr, index(c, cols, coarse.cols));
    }
  }
  return fine;
}

PiqeResult PiqeDetails(const GrayImage& image) {
  CheckImage(image, "Piqe");
  constexpr int kBlock = 16;
  constexpr double kActivityThreshold = 0.1;
  constexpr double kImpairedThreshold = 0.1;
  constexpr int kSegment = 6;
  constexpr int kSegments = kBlock - kSegment + 1;

  PiqeResult result;
  result.block_rows = (image.rows + kBlock - 1) / kBlock;
  result.block_cols = (image.cols + kBlock - 1) / kBlock;
  const int rows = result.block_rows * kBlock;
  const int cols = result.block_cols * kBlock;
  const std::size_t blocks = static_cast<std::size_t>(result.block_rows) * static_cast<std::size_t>(result.block_cols);
  result.active.assign(blocks, 0);
  result.artifact.assign(blocks, 0);
  result.noise.assign(blocks, 0);

  // np.pad(..., mode='symmetric') at the bottom and right: the edge repeated, period 2n.
  const auto mirror = [](int i, int n) {
    const int m = i % (2 * n);
    return m < n ? m : 2 * n - 1 - m;
  };
  const double max_value = *std::max_element(image.pixels.begin(), image.pixels.end());
  if (max_value == 0.0) return result;  // pypiqe divides by 0: NaNs everywhere, no active block, 100
  cv::Mat scaled(rows, cols, CV_64F);
  for (int r = 0; r < rows; ++r) {
    double* out = scaled.ptr<double>(r);
    const int sr = mirror(r, image.rows);
    for (int c = 0; c < cols; ++c) {
      // np.round rounds half to even, as nearbyint does in the default rounding mode.
      out[c] = std::nearbyint(255.0 * (image.at(sr, mirror(c, image.cols)) / max_value));
    }
  }
  cv::Mat mu;
  cv::Mat mu2;
  cv::GaussianBlur(scaled, mu, cv::Size(7, 7), 7.0 / 6.0, 7.0 / 6.0, cv::BORDER_REPLICATE);
  cv::GaussianBlur(scaled.mul(scaled), mu2, cv::Size(7, 7), 7.0 / 6.0, 7.0 / 6.0, cv::BORDER_REPLICATE);
  cv::Mat mscn(rows, cols, CV_64F);
  for (int r = 0; r < rows; ++r) {
    const double* pi = scaled.ptr<double>(r);
    const double* pm = mu.ptr<double>(r);
    const double* pm2 = mu2.ptr<double>(r);
    double* po = mscn.ptr<double>(r);
    for (int c = 0; c < cols; ++c) {
      const double sigma = std::sqrt(std::abs(pm2[c] - pm[c] * pm[c]));
      po[c] = (pi[c] - pm[c]) / (sigma + 1.0);
    }
  }

  double distorted = 0.0;
  std::vector<double> block(kBlock * kBlock);
  for (int br = 0; br < result.block_rows; ++br) {
    for (int bc = 0; bc < result.block_cols; ++bc) {
      for (int r = 0; r < kBlock; ++r) {
        const double* src = mscn.ptr<double>(br * kBlock + r) + bc * kBlock;
        std::copy(src, src + kBlock, block.begin() + r * kBlock);
      }
      const double var = SampleVariance(block.data(), kBlock * kBlock, 1);
      if (!(var > kActivityThreshold)) continue;
      const std::size_t index = static_cast<std::size_t>(br) * static_cast<std::size_t>(result.block_cols) + bc;
      result.active[index] = 1;
      ++result.active_blocks;

      // Noticeable artifacts: a six-pixel segment of an edge (top, right, bottom, left) that is flat.
      bool impaired = false;
      for (int s = 0; s < kSegments && !impaired; ++s) {
        const double top = std::sqrt(SampleVariance(&block[s], kSegment, 1));
        const double right = std::sqrt(SampleVariance(&block[s * kBlock + kBlock - 1], kSegment, kBlock));
        const double bottom = std::sqrt(SampleVariance(&block[(kBlock - 1) * kBlock + s], kSegment, 1));
        const double left = std::sqrt(SampleVariance(&block[s * kBlock], kSegment, kBlock));
        impaired = top < kImpairedThreshold || right < kImpairedThreshold || bottom < kImpairedThreshold ||
                   left < kImpairedThreshold;
      }

      // Noise: centre columns 7 and 8 against the surround, which pypiqe takes as the block without
      // columns 7 and 9 (it deletes column 7, then column 8 of what is left).
      std::vector<double> centre;
      std::vector<double> surround;
      centre.reserve(2 * kBlock);
      surround.reserve((kBlock - 2) * kBlock);
      for (int c : {7, 8}) {
        for (int r = 0; r < kBlock; ++r) centre.push_back(block[r * kBlock + c]);
      }
      for (int r = 0; r < kBlock; ++r) {
        for (int c = 0; c < kBlock; ++c) {
          if (c != 7 && c != 9) surround.push_back(block[r * kBlock + c]);
        }
      }
      const double centre_std = std::sqrt(SampleVariance(centre.data(), static_cast<int>(centre.size()), 1));
      const double surround_std = std::sqrt(SampleVariance(surround.data(), static_cast<int>(surround.size()), 1));
      double cen_sur = centre_std / surround_std;  // 0/0 is NaN (then 0, as pypiqe), x/0 infinite
      if (std::isnan(cen_sur)) cen_sur = 0.0;
      const double block_sigma = std::sqrt(var);
      const double beta = std::abs(block_sigma - cen_sur) / std::max(block_sigma, cen_sur);
      const bool noisy = block_sigma > 2.0 * beta;  // false when beta is NaN (inf/inf), as in NumPy

      if (impaired) {
        result.artifact[index] = 1;
        ++result.artifact_blocks;
      }
      if (noisy) {
        result.noise[index] = 1;
        ++result.noise_blocks;
      }
      distorted += (impaired ? 1.0 - var : 0.0) + (noisy ? var : 0.0);  // pypiqe's order of the sums
    }
  }
  result.score = (distorted + 1.0) / (1.0 + result.active_blocks) * 100.0;
  return result;
}

double Piqe(const GrayImage& image) {
  return PiqeDetails(image).score;
}

}  // namespace parmg::study
