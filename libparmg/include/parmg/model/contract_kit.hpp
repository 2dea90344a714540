// SPDX-License-Identifier: BSD-3-Clause
// The sensor-model contract test kit of the plugin SDK (docs/plugin-sdk.md). Header-only, needs
// only the model headers and the standard library, so a vendor runs it from any test framework:
//
//   const parmg::contract::Report report = parmg::contract::CheckSensorModel(model);
//   EXPECT_TRUE(report.passed) << report.Text();
//
// It checks what the host relies on: a sane raster, evidence only inside the field of view,
// finite and correctly sized outputs, no state carried between scans (unless declared),
// deterministic and thread-safe output, and it reports the time per scan.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "parmg/model/sensor_model.hpp"

namespace parmg::contract {

struct Options {
  int random_scans = 200;        ///< scans of random detections, in and out of the field of view
  int detections_per_scan = 40;  ///< typical; the kit also tries 0, 1 and 500
  std::uint64_t seed = 1;
  bool declares_state = false;  ///< the model keeps state between scans on purpose: skip that check
};

struct Report {
  bool passed = true;
  std::vector<std::string> failures;  ///< one line each, the first few of every kind
  std::size_t scans = 0;
  double mean_us_per_scan = 0.0;  ///< at detections_per_scan detections
  double max_us_per_scan = 0.0;

  [[nodiscard]] std::string Text() const {
    std::ostringstream o;
    o << (passed ? "PASSED" : "FAILED") << ": " << scans << " scans, " << mean_us_per_scan << " us per scan (max "
      << max_us_per_scan << " us)";
    for (const std::string& f : failures) o << "\n  " << f;
    return o.str();
  }
};

namespace detail {

inline bool SameBits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0);
}

inline bool SameEvidence(const PolarEvidence& a, const PolarEvidence& b) {
  if (!SameBits(a.los_reach_m, b.los_reach_m) || !SameBits(a.free_reach_m, b.free_reach_m) ||
      !SameBits(a.free_los_log_odds, b.free_los_log_odds) || !SameBits(a.free_nlos_log_odds, b.free_nlos_log_odds) ||
      !SameBits(a.patch_values, b.patch_values) || a.patches.size() != b.patches.size()) {
    return false;
  }
  for (std::size_t i = 0; i < a.patches.size(); ++i) {
    const OccupiedPatch &p = a.patches[i], &q = b.patches[i];
    const float fp[] = {p.range0_m,         p.azimuth0_rad, p.range_step_m,
                        p.azimuth_step_rad, p.peak_range_m, p.peak_azimuth_rad};
    const float fq[] = {q.range0_m,         q.azimuth0_rad, q.range_step_m,
                        q.azimuth_step_rad, q.peak_range_m, q.peak_azimuth_rad};
    if (std::memcmp(fp, fq, sizeof(fp)) != 0 || p.range_bins != q.range_bins || p.azimuth_bins != q.azimuth_bins ||
        p.values_offset != q.values_offset || p.dynamic != q.dynamic) {
      return false;
    }
  }
  return true;
}

class Checker {
 public:
  Checker(const SensorModel& model, Report& report) : model_(model), report_(report), grid_(model.Grid()) {}

  void Fail(const std::string& kind, const std::string& what) {
    report_.passed = false;
    if (++count_[kind] <= 3) report_.failures.push_back(kind + ": " + what);
  }

  bool CheckGrid() {
    const double half_pi = M_PI / 2.0;
    if (grid_.azimuth_bins == 0 || !(grid_.azimuth_step_rad > 0.0F) || grid_.range_bins == 0 ||
        !(grid_.range_step_m > 0.0F) || !std::isfinite(grid_.azimuth_min_rad)) {
      Fail("grid", "Grid() must have azimuth and range bins of positive size");
      return false;
    }
    if (grid_.azimuth_min_rad <= -half_pi || grid_.azimuth_max_rad() >= half_pi)
      Fail("grid", "the field of view must lie in (-90°, 90°)");
    return true;
  }

  // Evaluates and checks one scan; 'outside_only': every detection lies outside the field of view.
  PolarEvidence Evaluate(const RadarScan& scan, const std::vector<std::uint8_t>& dynamic, bool outside_only,
                         const std::string& label) {
    PolarEvidence out;
    out.Reset(grid_);
    try {
      model_.Evaluate(scan, dynamic, out);
    } catch (const std::exception& e) {
      Fail("throws", label + ": Evaluate threw: " + e.what());
      return out;
    }
    ++report_.scans;
    const std::size_t bins = grid_.azimuth_bins, ranges = grid_.range_bins;
    if (out.los_reach_m.size() != bins || out.free_reach_m.size() != bins || out.free_los_log_odds.size() != ranges ||
        out.free_nlos_log_odds.size() != ranges) {
      Fail("sizes", label + ": the per-bin arrays were resized");
      return out;
    }
    if (std::memcmp(&out.grid, &grid_, sizeof(PolarGrid)) != 0) Fail("sizes", label + ": the grid was changed");
    const float max_range = grid_.max_range_m();
    for (std::size_t k = 0; k < bins; ++k) {
      const float los = out.los_reach_m[k], fr = out.free_reach_m[k];
      if (!std::isfinite(los) || !std::isfinite(fr)) {
        Fail("finite", label + ": reach of azimuth bin " + std::to_string(k) + " is not finite");
      } else if (los < 0.0F || fr < los || fr > max_range * 1.0001F) {
        Fail("reach",
             label + ": azimuth bin " + std::to_string(k) + " needs 0 <= los_reach <= free_reach <= max range");
      } else if (outside_only && fr > 0.0F) {
        Fail("field of view", label + ": free evidence in azimuth bin " + std::to_string(k) +
                                  " from detections outside the field of view");
      }
    }
    for (std::size_t k = 0; k < ranges; ++k) {
      const float a = out.free_los_log_odds[k], b = out.free_nlos_log_odds[k];
      if (!std::isfinite(a) || !std::isfinite(b)) {
        Fail("finite", label + ": free log-odds of range bin " + std::to_string(k) + " are not finite");
      } else if (a > 0.0F || b > 0.0F) {
        Fail("free evidence", label + ": free log-odds must be <= 0 (range bin " + std::to_string(k) + ")");
      }
    }
    const double tolerance = grid_.azimuth_step_rad;
    for (const OccupiedPatch& p : out.patches) {
      const bool finite = std::isfinite(p.range0_m) && std::isfinite(p.azimuth0_rad) && std::isfinite(p.range_step_m) &&
                          std::isfinite(p.azimuth_step_rad) && std::isfinite(p.peak_range_m) &&
                          std::isfinite(p.peak_azimuth_rad);
      if (!finite || !(p.range_step_m > 0.0F) || !(p.azimuth_step_rad > 0.0F) || p.range_bins == 0 ||
          p.azimuth_bins == 0) {
        Fail("patch", label + ": a patch has non-finite or non-positive geometry");
        continue;
      }
      if (p.values_offset + static_cast<std::size_t>(p.range_bins) * p.azimuth_bins > out.patch_values.size()) {
        Fail("patch", label + ": a patch's values lie beyond patch_values");
        continue;
      }
      if (outside_only) Fail("field of view", label + ": a patch from a detection outside the field of view");
      if (p.peak_azimuth_rad < grid_.azimuth_min_rad - tolerance ||
          p.peak_azimuth_rad > grid_.azimuth_max_rad() + tolerance || p.peak_range_m < 0.0F ||
          p.peak_range_m > max_range * 1.0001F) {
        Fail("field of view", label + ": a patch's peak lies outside the field of view");
      }
    }
    for (const float v : out.patch_values) {
      if (!std::isfinite(v)) {
        Fail("finite", label + ": a patch value is not finite");
        break;
      }
    }
    return out;
  }

 private:
  const SensorModel& model_;
  Report& report_;
  PolarGrid grid_;
  std::map<std::string, int> count_;
};

}  // namespace detail

/// Runs the contract on 'model'; never throws for a misbehaving model (that is a failure).
inline Report CheckSensorModel(const SensorModel& model, const Options& options = {}) {
  Report report;
  detail::Checker check(model, report);
  if (!check.CheckGrid()) return report;
  const PolarGrid grid = model.Grid();
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const double az_lo = grid.azimuth_min_rad, az_hi = grid.azimuth_max_rad(), r_max = grid.max_range_m();
  auto detection = [&](double r, double a) {
    RadarDetection d;
    d.x_m = static_cast<float>(r * std::cos(a));
    d.y_m = static_cast<float>(r * std::sin(a));
    d.rcs_dbsm = static_cast<float>(-20.0 + 60.0 * u01(rng));
    d.vx_comp_mps = static_cast<float>(-10.0 + 20.0 * u01(rng));
    d.vy_comp_mps = static_cast<float>(-2.0 + 4.0 * u01(rng));
    d.dyn_prop = 1;
    d.ambig_state = 3;
    d.is_quality_valid = 1;
    return d;
  };
  auto random_scan = [&](int n, bool inside) {
    RadarScan scan;
    scan.sensor = "CONTRACT";
    for (int i = 0; i < n; ++i) {
      if (inside) {
        scan.detections.push_back(detection(0.5 + (r_max - 0.5) * u01(rng), az_lo + (az_hi - az_lo) * u01(rng)));
      } else if (u01(rng) < 0.5) {  // beyond the azimuth limits (also behind the sensor)
        const double a = az_hi + 0.05 + (M_PI - az_hi - 0.1) * u01(rng);
        scan.detections.push_back(detection(1.0 + (r_max - 1.0) * u01(rng), u01(rng) < 0.5 ? a : -a));
      } else {  // beyond the range
        scan.detections.push_back(detection(r_max * (1.05 + u01(rng)), az_lo + (az_hi - az_lo) * u01(rng)));
      }
    }
    return scan;
  };
  auto flags = [&](const RadarScan& scan) {
    std::vector<std::uint8_t> f(scan.detections.size());
    for (auto& x : f) x = u01(rng) < 0.2 ? 1 : 0;
    return f;
  };

  // Edge cases: nothing, one target at boresight, the edges of the field of view, a crowd.
  {
    RadarScan empty;
    check.Evaluate(empty, {}, true, "empty scan");
    RadarScan one;
    one.detections.push_back(detection(0.5 * r_max, 0.5 * (az_lo + az_hi)));
    check.Evaluate(one, {0}, false, "one detection");
    RadarScan edges;
    for (const double a : {az_lo + 1e-4, az_hi - 1e-4})
      for (const double r : {0.3, 0.999 * r_max}) edges.detections.push_back(detection(r, a));
    check.Evaluate(edges, std::vector<std::uint8_t>(edges.detections.size(), 0), false, "edges of the field of view");
    const RadarScan crowd = random_scan(500, true);
    check.Evaluate(crowd, flags(crowd), false, "500 detections");
    const RadarScan outside = random_scan(60, false);
    check.Evaluate(outside, flags(outside), true, "detections outside the field of view");
  }
  // Random scans: determinism, no state between scans, time per scan.
  std::vector<double> times_us;
  for (int s = 0; s < options.random_scans; ++s) {
    const RadarScan scan = random_scan(options.detections_per_scan, u01(rng) < 0.9);
    const std::vector<std::uint8_t> dyn = flags(scan);
    const auto t0 = std::chrono::steady_clock::now();
    const PolarEvidence first = check.Evaluate(scan, dyn, false, "random scan " + std::to_string(s));
    times_us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
    if (s % 10 != 0) continue;
    const PolarEvidence again = check.Evaluate(scan, dyn, false, "repeat");
    if (!detail::SameEvidence(first, again)) check.Fail("deterministic", "the same scan twice gave different evidence");
    if (!options.declares_state) {
      const RadarScan other = random_scan(options.detections_per_scan, true);
      check.Evaluate(other, flags(other), false, "another scan");
      const PolarEvidence after = check.Evaluate(scan, dyn, false, "after another scan");
      if (!detail::SameEvidence(first, after))
        check.Fail("state", "a scan's evidence changed after another scan was evaluated (state between scans)");
    }
    if (s % 50 == 0) {  // the host shares one model between threads (parmg map --jobs)
      PolarEvidence a, b;
      a.Reset(grid);
      b.Reset(grid);
      bool threw = false;
      std::thread t([&] {
        try {
          model.Evaluate(scan, dyn, a);
        } catch (...) {
          threw = true;
        }
      });
      try {
        model.Evaluate(scan, dyn, b);
      } catch (...) {
        threw = true;
      }
      t.join();
      if (!threw && (!detail::SameEvidence(first, a) || !detail::SameEvidence(first, b)))
        check.Fail("thread-safe", "two threads evaluating the same scan got different evidence");
    }
  }
  if (!times_us.empty()) {
    double sum = 0.0;
    for (const double t : times_us) sum += t;
    report.mean_us_per_scan = sum / static_cast<double>(times_us.size());
    report.max_us_per_scan = *std::max_element(times_us.begin(), times_us.end());
  }
  return report;
}

}  // namespace parmg::contract
