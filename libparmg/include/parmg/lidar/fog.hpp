// SPDX-License-Identifier: BSD-3-Clause
// Synthetic fog on LiDAR sweeps (`parmg fog`, docs/fog.md): Koschmieder's transmission
// t = exp(-beta l) as Bijelic et al. (Seeing Through Fog, CVPR 2020) apply it to a LiDAR, with the
// HDL's noise floor n and gain g: points beyond the maximum range r_max = -ln(n / (I + g)) / (2 beta)
// are lost or become back-scatter from the fog itself, the others are attenuated.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "parmg/io/lidar_pcd_bin.hpp"

namespace parmg::lidar {

/// How a file's intensities enter the formula (both write back on the file's own 0..255 scale).
enum class FogIntensity {
  kRaw,   ///< nuScenes's 0..255 as it is (the default: what reproduces the thesis's visibilities)
  kUnit,  ///< divided by 255, the reflectance in [0, 1] the reference code feeds
};

/// "raw" or "unit".
const char* FogIntensityName(FogIntensity convention);
/// The convention named 'name'; InputError naming 'what' (e.g. "--intensity") and the value otherwise.
FogIntensity ParseFogIntensity(const std::string& name, const std::string& what);

/// The model's parameters. Defaults: the reference code's for the HDL-64 S3D, which the thesis applies
/// to nuScenes's HDL-32E.
struct FogOptions {
  double beta = 0.05;                  ///< nominal extinction coefficient [1/m], > 0
  double noise_floor = 0.04;           ///< n
  double gain = 0.45;                  ///< g
  double near_drop_m = 2.0;            ///< points at this range or closer are dropped (the reference's dmin)
  bool randomize_beta = true;          ///< add the smooth random field over azimuth and height to beta
  double random_scatter_share = 0.05;  ///< share of the scatter candidates copied to a random range
  FogIntensity intensity = FogIntensity::kRaw;
  std::uint64_t seed = 1;  ///< with the file's name and beta, seeds the file's own random stream
};

/// InputError naming 'what' and the field for options the model cannot run with (beta <= 0 or not
/// finite, n or g <= 0, a negative near drop, a share outside [0, 1]).
void CheckFogOptions(const FogOptions& options, const std::string& what = "fog options");

/// What the fog did to the points of one or more sweeps. Every input point is counted once in
/// passed_radar, dropped_near, kept, lost or cloud_scatter; random_scatter points are extra.
struct FogStats {
  std::uint64_t points_in = 0;
  std::uint64_t passed_radar = 0;    ///< ring == kRadarRing: radar sees through fog, passed on untouched
  std::uint64_t dropped_near = 0;    ///< range <= near_drop_m
  std::uint64_t kept = 0;            ///< range < r_max: kept where it was, intensity attenuated
  std::uint64_t lost = 0;            ///< range >= r_max, lost
  std::uint64_t cloud_scatter = 0;   ///< range >= r_max, not lost: moved to ln 2 / beta with I / 2
  std::uint64_t random_scatter = 0;  ///< copies at a random range on a beam (extra points)
  double intensity_in_sum = 0.0;     ///< over the LiDAR points in (not the radar's)
  double intensity_out_sum = 0.0;    ///< over the LiDAR points out (kept and both scatters)
  double beta_sum = 0.0;             ///< the points' own beta, over the points beyond the near drop

  [[nodiscard]] std::uint64_t points_out() const { return passed_radar + kept + cloud_scatter + random_scatter; }
  FogStats& operator+=(const FogStats& other);
};

/// The maximum range [m] for an intensity as the formula takes it (after the convention):
/// -ln(n / (I + g)) / (2 beta); a negative I counts as 0.
double FogMaxRange(double formula_intensity, double beta, double noise_floor = 0.04, double gain = 0.45);
/// The probability that a point beyond r_max is lost: 1 - sqrt(n / (I + g)).
double FogLossProbability(double formula_intensity, double noise_floor = 0.04, double gain = 0.45);
/// A file's intensity as the formula takes it under 'convention'.
double FormulaIntensity(double file_intensity, FogIntensity convention);
/// The thesis's visibility 2.5 / beta [m] (50 / 37.3 / 29.7 / 25 m at 0.05 / 0.067 / 0.084 / 0.1):
/// r_max of a raw intensity of 5.5, n e^5 - g.
double ThesisVisibility(double beta);

/// The random stream of the fog: std::mt19937_64 (whose sequence the standard specifies) with our
/// own conversions, so every standard library draws the same numbers.
class FogRandom {
 public:
  explicit FogRandom(std::uint64_t seed) : engine_(seed) {}
  /// Uniform in [0, 1): the top 53 bits of one engine output times 2^-53.
  double Uniform();
  /// Uniform integer in [0, n), n >= 1: rejection of the engine outputs at or above the largest
  /// multiple of n, then the remainder (unbiased).
  std::uint64_t Below(std::uint64_t n);

 private:
  std::mt19937_64 engine_;
};

/// The seed of one file's stream: splitmix64 mixes of 'seed', the FNV-1a hash of 'file_name' (the
/// file's name without its folder) and the bits of 'beta' (docs/fog.md, "Determinism"). A file's
/// result so depends on neither the order files are fogged in nor --jobs.
std::uint64_t FogFileSeed(std::uint64_t seed, const std::string& file_name, double beta);

/// The smooth random field added to beta: a sum of |A_k sin(a + oa_k) + B_k sin(a + f_k h + ob_k)|
/// over k < K, a the azimuth atan2(y, x) in the sensor frame, h the height z [m]; K in 6..9, f_k in
/// 0..4, the phases uniform in [0, 2 pi), A_k, B_k uniform in [0, 0.05 / K). So it lies in [0, 0.1)
/// and averages about 0.023 1/m over directions and fields.
class BetaField {
 public:
  static constexpr int kMaxComponents = 9;
  /// No field: At() is 0.
  BetaField() = default;
  /// Draws a field from 'random' (in this order: K, then per component f_k, oa_k, ob_k, A_k, B_k).
  static BetaField Draw(FogRandom& random);
  /// The field's value at a point of the sensor frame.
  [[nodiscard]] double At(double x, double y, double z) const;
  [[nodiscard]] int components() const { return count_; }
  /// The largest value it can take: the sum of A_k + B_k.
  [[nodiscard]] double Bound() const;

 private:
  int count_ = 0;
  // Per component: A cos oa, A sin oa (the azimuth term expanded), B, cos ob, sin ob, f.
  std::array<double, kMaxComponents> a_cos_{}, a_sin_{}, b_{}, b_cos_{}, b_sin_{};
  std::array<int, kMaxComponents> f_{};
};

/// Fogs sweeps one after the other with reused buffers: after the first sweeps Apply allocates
/// nothing unless a sweep is larger than all before it.
class Fogger {
 public:
  /// CheckFogOptions first.
  explicit Fogger(const FogOptions& options);

  /// Fogs 'in' into 'out' (resized, capacity kept) with the stream of FogFileSeed(options.seed,
  /// file_name, options.beta); adds what it did to 'stats'. 'in' and 'out' must differ.
  /// Output order: for each input point in order, itself (kept, cloud scatter or radar) or nothing;
  /// then the random scatter, in the order of the points it copies.
  void Apply(const std::vector<LidarPoint>& in, const std::string& file_name, std::vector<LidarPoint>& out,
             FogStats& stats);
  /// The same with a stream seed of the caller's.
  void ApplyWithStream(const std::vector<LidarPoint>& in, std::uint64_t stream_seed, std::vector<LidarPoint>& out,
                       FogStats& stats);

  [[nodiscard]] const FogOptions& options() const { return options_; }
  /// The field the last Apply drew (empty without randomize_beta).
  [[nodiscard]] const BetaField& last_field() const { return field_; }

 private:
  struct Candidate {
    std::size_t index;
    double range;  // the new range
    double beta;   // the point's own
  };
  // ln((I + g) / n) and sqrt(n / (I + g)) for a file intensity: tabulated for the whole numbers
  // 0..255 (every nuScenes value), else computed.
  void Formula(float file_intensity, double& log_ratio, double& survive) const;

  FogOptions options_;
  std::array<double, 256> log_ratio_{}, survive_{};
  BetaField field_;
  std::vector<Candidate> candidates_;
};

}  // namespace parmg::lidar
