// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/pipeline/calibrate.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/core/optim.hpp>

#include "parmg/core/error.hpp"
#include "parmg/model/model_helpers.hpp"
#include "parmg/pipeline/parallel.hpp"

namespace parmg::pipeline {
namespace {

// Each scene's accuracy (mean over its scored frames), mapping 'jobs' scenes at a time.
std::vector<AccuracyMetrics> ScoreScenes(const ConfigFile& config, const std::vector<CalibrationScene>& scenes,
                                         int jobs) {
  const std::shared_ptr<const SensorModel> model = MakeSensorModel(config.model);  // one thread: see map_command
  std::vector<AccuracyMetrics> out(scenes.size());
  ParallelFor(
      scenes.size(), jobs,
      [&](std::size_t k) {
        SceneRunOptions run;
        run.scores_only = true;
        SceneExtras extras;
        extras.lidar_reference = scenes[k].lidar;
        const SceneSummary s = RunScene(scenes[k].input, config, model, "unused", run, extras);
        out[k] = s.accuracy ? s.accuracy->mean_over_frames : AccuracyMetrics{};
      },
      OnError::kFinishAll);
  return out;
}

double OrZero(double v) {
  return std::isnan(v) ? 0.0 : v;
}

// A bounded parameter from an unbounded search variable: lo + (hi - lo) · logistic(u).
double FromSearch(const FittedParam& p, double u) {
  return p.lo + (p.hi - p.lo) * ism::Probability(u);
}
double ToSearch(const FittedParam& p, double v) {
  const double share = std::clamp((v - p.lo) / (p.hi - p.lo), 0.02, 0.98);
  return std::log(share / (1.0 - share));
}

class Objective final : public cv::MinProblemSolver::Function {
 public:
  explicit Objective(const CalibrationRequest& r) : r_(r) {}
  [[nodiscard]] int getDims() const override { return static_cast<int>(r_.params.size()); }
  double calc(const double* u) const override {
    std::vector<double> values;
    for (std::size_t i = 0; i < r_.params.size(); ++i) values.push_back(FromSearch(r_.params[i], u[i]));
    const double objective = ScoreConfig(WithParams(r_.base, r_.params, values), r_.fit, r_.jobs).objective;
    ++evaluations_;
    if (objective > best_) best_ = objective, best_values_ = values;
    if (r_.on_evaluation) r_.on_evaluation(evaluations_, values, objective);
    return -objective;
  }
  [[nodiscard]] int evaluations() const { return evaluations_; }
  [[nodiscard]] const std::vector<double>& best_values() const { return best_values_; }

 private:
  const CalibrationRequest& r_;
  mutable int evaluations_ = 0;
  mutable double best_ = -1.0;
  mutable std::vector<double> best_values_;
};

// One parameter: golden-section search in the search variable over [-4, 4] (2 % to 98 % of the
// bounds), until the bracket's objective values differ by less than the tolerance, or the budget
// is spent (the caller reads that as no convergence).
void GoldenSection(const Objective& f, const CalibrationRequest& r) {
  const double g = (std::sqrt(5.0) - 1.0) / 2.0;
  double a = -4.0, b = 4.0;
  double c = b - g * (b - a), d = a + g * (b - a);
  double fc = f.calc(&c), fd = f.calc(&d);
  while (f.evaluations() < r.max_evaluations) {
    if (std::abs(fc - fd) < r.tolerance && b - a < 0.5) return;
    if (fc < fd) {
      b = d, d = c, fd = fc;
      c = b - g * (b - a);
      fc = f.calc(&c);
    } else {
      a = c, c = d, fc = fd;
      d = a + g * (b - a);
      fd = f.calc(&d);
    }
  }
}

}  // namespace

ConfigFile WithParams(const ConfigFile& base, const std::vector<FittedParam>& params,
                      const std::vector<double>& values) {
  ConfigFile c = base;
  for (std::size_t i = 0; i < params.size(); ++i) c.model.params.SetNumbers(params[i].name, {values[i]});
  return c;
}

CalibrationScores ScoreConfig(const ConfigFile& config, const std::vector<CalibrationScene>& scenes, int jobs) {
  CalibrationScores s;
  const std::vector<AccuracyMetrics> per_scene = ScoreScenes(config, scenes, jobs);
  for (const auto& [name, member] : AccuracyScores()) {
    double sum = 0.0;
    for (const AccuracyMetrics& m : per_scene) sum += OrZero(m.*member);
    s.mean.*member = per_scene.empty() ? 0.0 : sum / static_cast<double>(per_scene.size());
  }
  s.objective = (s.mean.roc_auc + s.mean.miou) / 2.0;
  return s;
}

CalibrationResult Calibrate(const CalibrationRequest& r) {
  if (r.fit.empty() || r.report.empty())
    throw InputError("calibrate: needs scenes with LIDAR_TOP sweeps to fit on and others to report on");
  if (r.params.empty()) throw InputError("calibrate: no parameter to fit");
  for (const FittedParam& p : r.params) {
    if (!(std::isfinite(p.lo) && std::isfinite(p.hi) && p.lo < p.hi))
      throw InputError(fmt::format("calibrate: {}: bounds [{}, {}] must be finite and increasing", p.name, p.lo, p.hi));
    const auto& numbers = r.base.model.params.numbers();
    const auto it = numbers.find(p.name);
    if (it != numbers.end() && it->second.size() != 1)
      throw InputError("calibrate: sensor_model.params." + p.name + " is a list, not a number to fit");
  }
  // 1. Nelder-Mead from the base's values (or the middle of the bounds) in the search variables.
  cv::Mat u(1, static_cast<int>(r.params.size()), CV_64F);
  for (std::size_t i = 0; i < r.params.size(); ++i) {
    const FittedParam& p = r.params[i];
    u.at<double>(0, static_cast<int>(i)) = ToSearch(p, r.base.model.params.Number(p.name, (p.lo + p.hi) / 2.0));
  }
  const cv::Ptr<Objective> objective = cv::makePtr<Objective>(r);
  if (r.params.size() == 1) {
    GoldenSection(*objective, r);  // OpenCV's Nelder-Mead needs two dimensions or more
  } else {
    const cv::Ptr<cv::DownhillSolver> solver = cv::DownhillSolver::create();
    solver->setFunction(objective);
    solver->setInitStep(cv::Mat::ones(1, u.cols, CV_64F));
    solver->setTermCriteria(
        cv::TermCriteria(cv::TermCriteria::MAX_ITER + cv::TermCriteria::EPS, r.max_evaluations, r.tolerance));
    solver->minimize(u);
  }
  // 2. Converged only if the simplex closed within the budget.
  if (objective->evaluations() >= r.max_evaluations)
    throw InputError(
        fmt::format("calibrate: the fit did not converge within {} evaluations (--max-evaluations); "
                    "nothing written",
                    r.max_evaluations));
  CalibrationResult result;
  result.evaluations = objective->evaluations();
  // The best configuration scored (the solver's returned point need not be one it scored).
  result.values = objective->best_values();
  // 3. Before and after, on the fitting scenes and on the others.
  const ConfigFile fitted = WithParams(r.base, r.params, result.values);
  result.fit_before = ScoreConfig(r.base, r.fit, r.jobs);
  result.fit_after = ScoreConfig(fitted, r.fit, r.jobs);
  result.report_before = ScoreConfig(r.base, r.report, r.jobs);
  result.report_after = ScoreConfig(fitted, r.report, r.jobs);
  return result;
}

}  // namespace parmg::pipeline
