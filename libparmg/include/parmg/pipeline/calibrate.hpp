// SPDX-License-Identifier: BSD-3-Clause
// Fitting a sensor model's parameters to a drive's own LiDAR (`parmg calibrate`, docs/radar-ism.md,
// "A model fitted to your radar"): Nelder-Mead over bounded parameters, the objective the scores
// against the LiDAR-visible reference on the fitting scenes, the result reported on the others.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "parmg/io/config_file.hpp"
#include "parmg/io/lidar_reference.hpp"
#include "parmg/pipeline/scene_run.hpp"

namespace parmg::pipeline {

/// One fitted parameter of the sensor model (sensor_model.params.<name>), searched in [lo, hi].
struct FittedParam {
  std::string name;
  double lo = 0.0, hi = 1.0;
};

/// A scene with its LiDAR reference.
struct CalibrationScene {
  SceneInput input;
  std::shared_ptr<const LidarReferenceInput> lidar;
};

struct CalibrationRequest {
  ConfigFile base;  ///< the model and everything else; the fitted params start from its values
  std::vector<FittedParam> params;
  std::vector<CalibrationScene> fit, report;  ///< fitted on 'fit', reported on 'report'
  int max_evaluations = 60;                   ///< Nelder-Mead's budget; reaching it is no convergence
  double tolerance = 1e-3;                    ///< the simplex's spread of the objective at convergence
  int jobs = 1;                               ///< scenes mapped in parallel per evaluation
  /// Called after every evaluation: its number, the parameter values, the objective.
  std::function<void(int, const std::vector<double>&, double)> on_evaluation;
};

/// Scores of one configuration over scenes: the mean over scenes of each scene's mean over frames.
struct CalibrationScores {
  AccuracyMetrics mean;
  double objective = 0.0;  ///< (ROC AUC + mIoU) / 2: ranking and density at once
};

struct CalibrationResult {
  std::vector<double> values;  ///< fitted, in the order of the request's params
  int evaluations = 0;
  CalibrationScores fit_before, fit_after, report_before, report_after;
};

/// The mean scores of 'config' over 'scenes' against their LiDAR references.
CalibrationScores ScoreConfig(const ConfigFile& config, const std::vector<CalibrationScene>& scenes, int jobs);

/// Fits the params. InputError when a param is not a number of the base model, a bound is bad,
/// 'fit' or 'report' is empty, or the search does not converge within max_evaluations (saying so).
CalibrationResult Calibrate(const CalibrationRequest& request);

/// The base config with the params set to 'values'.
ConfigFile WithParams(const ConfigFile& base, const std::vector<FittedParam>& params,
                      const std::vector<double>& values);

}  // namespace parmg::pipeline
