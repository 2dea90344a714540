// SPDX-License-Identifier: BSD-3-Clause
// Synthetic LiDAR fog (docs/fog.md). The algorithm follows Bijelic et al.'s description and their
// public code's steps (SeeingThroughFog, tools/DatasetFoggification); the code is our own.
#include "parmg/lidar/fog.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include "parmg/core/error.hpp"

namespace parmg::lidar {
namespace {

constexpr double kTwoPi = 6.283185307179586476925286766559;
constexpr double kLn2 = 0.693147180559945309417232121458;

std::uint64_t SplitMix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30U)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27U)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31U);
}

std::uint64_t Fnv1a64(const std::string& text) {
  std::uint64_t h = 0xCBF29CE484222325ULL;
  for (const char c : text) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001B3ULL;
  }
  return h;
}

std::string Number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", v);
  return text;
}

}  // namespace

const char* FogIntensityName(FogIntensity convention) {
  return convention == FogIntensity::kRaw ? "raw" : "unit";
}

FogIntensity ParseFogIntensity(const std::string& name, const std::string& what) {
  if (name == "raw") return FogIntensity::kRaw;
  if (name == "unit") return FogIntensity::kUnit;
  throw InputError(what + " " + name +
                   ": must be raw (nuScenes's 0..255 fed to the formula as they are) or unit (divided by 255)");
}

void CheckFogOptions(const FogOptions& o, const std::string& what) {
  const auto fail = [&](const std::string& field, double value, const std::string& rule) {
    throw InputError(what + ": " + field + " " + Number(value) + ": " + rule);
  };
  if (!(o.beta > 0.0) || !std::isfinite(o.beta)) fail("beta", o.beta, "must be a number > 0 [1/m]");
  if (!(o.noise_floor > 0.0) || !std::isfinite(o.noise_floor)) fail("noise floor n", o.noise_floor, "must be > 0");
  if (!(o.gain > 0.0) || !std::isfinite(o.gain)) fail("gain g", o.gain, "must be > 0");
  if (!(o.near_drop_m >= 0.0) || !std::isfinite(o.near_drop_m)) fail("near drop", o.near_drop_m, "must be >= 0 m");
  if (!(o.random_scatter_share >= 0.0 && o.random_scatter_share <= 1.0)) {
    fail("random scatter share", o.random_scatter_share, "must be in [0, 1]");
  }
}

FogStats& FogStats::operator+=(const FogStats& o) {
  points_in += o.points_in;
  passed_radar += o.passed_radar;
  dropped_near += o.dropped_near;
  kept += o.kept;
  lost += o.lost;
  cloud_scatter += o.cloud_scatter;
  random_scatter += o.random_scatter;
  intensity_in_sum += o.intensity_in_sum;
  intensity_out_sum += o.intensity_out_sum;
  beta_sum += o.beta_sum;
  return *this;
}

double FogMaxRange(double formula_intensity, double beta, double noise_floor, double gain) {
  // The expression Fogger uses, so that both agree to the bit.
  return std::log((std::max(0.0, formula_intensity) + gain) / noise_floor) / (2.0 * beta);
}

double FogLossProbability(double formula_intensity, double noise_floor, double gain) {
  return 1.0 - std::sqrt(noise_floor / (std::max(0.0, formula_intensity) + gain));
}

double FormulaIntensity(double file_intensity, FogIntensity convention) {
  return convention == FogIntensity::kRaw ? file_intensity : file_intensity / 255.0;
}

double ThesisVisibility(double beta) {
  return 2.5 / beta;
}

double FogRandom::Uniform() {
  return static_cast<double>(engine_() >> 11U) * 0x1.0p-53;
}

std::uint64_t FogRandom::Below(std::uint64_t n) {
  // The largest multiple of n that 2^64 holds, as limit = 2^64 - (2^64 mod n); outputs at or
  // above it would favour the small remainders.
  const std::uint64_t excess = (std::numeric_limits<std::uint64_t>::max() % n + 1) % n;  // 2^64 mod n
  for (;;) {
    const std::uint64_t v = engine_();
    if (excess == 0 || v < std::numeric_limits<std::uint64_t>::max() - excess + 1) return v % n;
  }
}

std::uint64_t FogFileSeed(std::uint64_t seed, const std::string& file_name, double beta) {
  std::uint64_t beta_bits = 0;
  static_assert(sizeof beta_bits == sizeof beta, "double is 64 bits");
  std::memcpy(&beta_bits, &beta, sizeof beta);
  return SplitMix64(seed ^ SplitMix64(Fnv1a64(file_name) ^ SplitMix64(beta_bits)));
}

BetaField BetaField::Draw(FogRandom& random) {
  BetaField f;
  f.count_ = 6 + static_cast<int>(random.Below(4));
  const double amplitude = 0.05 / f.count_;
  for (int k = 0; k < f.count_; ++k) {
    const auto i = static_cast<std::size_t>(k);
    f.f_[i] = static_cast<int>(random.Below(5));
    const double oa = kTwoPi * random.Uniform();
    const double ob = kTwoPi * random.Uniform();
    const double a = amplitude * random.Uniform();
    const double b = amplitude * random.Uniform();
    f.a_cos_[i] = a * std::cos(oa);
    f.a_sin_[i] = a * std::sin(oa);
    f.b_[i] = b;
    f.b_cos_[i] = std::cos(ob);
    f.b_sin_[i] = std::sin(ob);
  }
  return f;
}

double BetaField::Bound() const {
  double sum = 0.0;
  for (std::size_t i = 0; i < static_cast<std::size_t>(count_); ++i) sum += std::hypot(a_cos_[i], a_sin_[i]) + b_[i];
  return sum;
}

double BetaField::At(double x, double y, double z) const {
  if (count_ == 0) return 0.0;
  // sin(a + phi) = sin a cos phi + cos a sin phi, with cos a, sin a from x and y (no atan2), and
  // e^(i f h) as powers of one e^(i h).
  const double rho = std::sqrt(x * x + y * y);
  const double c = rho > 0.0 ? x / rho : 1.0;
  const double s = rho > 0.0 ? y / rho : 0.0;
  double re[5], im[5];
  re[0] = 1.0;
  im[0] = 0.0;
  re[1] = std::cos(z);
  im[1] = std::sin(z);
  for (int p = 2; p < 5; ++p) {
    re[p] = re[p - 1] * re[1] - im[p - 1] * im[1];
    im[p] = re[p - 1] * im[1] + im[p - 1] * re[1];
  }
  double sum = 0.0;
  for (std::size_t i = 0; i < static_cast<std::size_t>(count_); ++i) {
    const auto p = static_cast<std::size_t>(f_[i]);
    const double cos_psi = b_cos_[i] * re[p] - b_sin_[i] * im[p];
    const double sin_psi = b_sin_[i] * re[p] + b_cos_[i] * im[p];
    sum += std::fabs(s * (a_cos_[i] + b_[i] * cos_psi) + c * (a_sin_[i] + b_[i] * sin_psi));
  }
  return sum;
}

Fogger::Fogger(const FogOptions& options) : options_(options) {
  CheckFogOptions(options_);
  for (std::size_t i = 0; i < log_ratio_.size(); ++i) {
    const double intensity = FormulaIntensity(static_cast<double>(i), options_.intensity);
    log_ratio_[i] = std::log((intensity + options_.gain) / options_.noise_floor);
    survive_[i] = std::sqrt(options_.noise_floor / (intensity + options_.gain));
  }
}

void Fogger::Formula(float file_intensity, double& log_ratio, double& survive) const {
  if (file_intensity >= 0.0F && file_intensity <= 255.0F) {
    const auto whole = static_cast<std::size_t>(file_intensity);
    if (static_cast<float>(whole) == file_intensity) {
      log_ratio = log_ratio_[whole];
      survive = survive_[whole];
      return;
    }
  }
  const double intensity = std::max(0.0, FormulaIntensity(file_intensity, options_.intensity));
  log_ratio = std::log((intensity + options_.gain) / options_.noise_floor);
  survive = std::sqrt(options_.noise_floor / (intensity + options_.gain));
}

void Fogger::Apply(const std::vector<LidarPoint>& in, const std::string& file_name, std::vector<LidarPoint>& out,
                   FogStats& stats) {
  ApplyWithStream(in, FogFileSeed(options_.seed, file_name, options_.beta), out, stats);
}

void Fogger::ApplyWithStream(const std::vector<LidarPoint>& in, std::uint64_t stream_seed, std::vector<LidarPoint>& out,
                             FogStats& stats) {
  FogRandom random(stream_seed);
  field_ = options_.randomize_beta ? BetaField::Draw(random) : BetaField();
  out.clear();
  out.reserve(in.size() + static_cast<std::size_t>(options_.random_scatter_share * static_cast<double>(in.size())) + 1);
  candidates_.clear();
  const double near = options_.near_drop_m;
  FogStats s;
  s.points_in = in.size();
  for (std::size_t i = 0; i < in.size(); ++i) {
    const LidarPoint& p = in[i];
    if (p.ring == kRadarRing) {
      out.push_back(p);
      ++s.passed_radar;
      continue;
    }
    s.intensity_in_sum += p.intensity;
    const double x = p.x, y = p.y, z = p.z;
    const double d = std::sqrt(x * x + y * y + z * z);
    if (d <= near) {
      ++s.dropped_near;
      continue;
    }
    const double beta = options_.beta + field_.At(x, y, z);
    s.beta_sum += beta;
    double log_ratio = 0.0, survive = 1.0;
    Formula(p.intensity, log_ratio, survive);
    const double r_max = log_ratio / (2.0 * beta);
    const double scatter_range = kLn2 / beta;  // where the fog's back-scatter peaks; <= r_max when (I + g) / n >= 4
    const bool loses = random.Uniform() < 1.0 - survive;
    if (d < r_max) {
      LidarPoint q = p;
      q.intensity = static_cast<float>(p.intensity * std::exp(-beta * d));
      s.intensity_out_sum += q.intensity;
      out.push_back(q);
      ++s.kept;
      // A random-scatter candidate (the reference: within ln 2 / beta and not lost by the draw).
      if (d <= scatter_range && !loses) {
        const double range = random.Uniform() * d;
        if (range > near) candidates_.push_back(Candidate{i, range, beta});
      }
    } else if (loses) {
      ++s.lost;
    } else {
      const double scale = scatter_range / d;
      LidarPoint q = p;
      q.x = static_cast<float>(x * scale);
      q.y = static_cast<float>(y * scale);
      q.z = static_cast<float>(z * scale);
      q.intensity = 0.5F * p.intensity;  // I exp(-beta ln 2 / beta)
      s.intensity_out_sum += q.intensity;
      out.push_back(q);
      ++s.cloud_scatter;
    }
  }
  // A fixed share of the candidates, drawn without replacement (a partial Fisher-Yates shuffle),
  // then put back in the order of the points they copy.
  const std::size_t m = candidates_.size();
  const auto chosen = static_cast<std::size_t>(options_.random_scatter_share * static_cast<double>(m));
  for (std::size_t k = 0; k < chosen; ++k) {
    const std::size_t j = k + static_cast<std::size_t>(random.Below(m - k));
    std::swap(candidates_[k], candidates_[j]);
  }
  std::sort(candidates_.begin(), candidates_.begin() + static_cast<std::ptrdiff_t>(chosen),
            [](const Candidate& a, const Candidate& b) { return a.index < b.index; });
  for (std::size_t k = 0; k < chosen; ++k) {
    const Candidate& c = candidates_[k];
    const LidarPoint& p = in[c.index];
    const double x = p.x, y = p.y, z = p.z;
    const double scale = c.range / std::sqrt(x * x + y * y + z * z);
    LidarPoint q = p;
    q.x = static_cast<float>(x * scale);
    q.y = static_cast<float>(y * scale);
    q.z = static_cast<float>(z * scale);
    q.intensity = static_cast<float>(p.intensity * std::exp(-c.beta * c.range));
    s.intensity_out_sum += q.intensity;
    out.push_back(q);
  }
  s.random_scatter = chosen;
  stats += s;
}

}  // namespace parmg::lidar
