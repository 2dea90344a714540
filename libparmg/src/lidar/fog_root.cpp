// SPDX-License-Identifier: BSD-3-Clause
// parmg fog's dataroots (docs/fog.md, "Output").
#include "parmg/lidar/fog_root.hpp"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <mutex>
#include <set>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "parmg/core/error.hpp"
#include "parmg/io/lidar_bev.hpp"
#include "parmg/io/lidar_pcd_bin.hpp"
#include "parmg/io/map_writers.hpp"
#include "parmg/io/nuscenes_dataset.hpp"

namespace parmg::lidar {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

std::string Trimmed(const std::string& text) {
  const std::size_t a = text.find_first_not_of(" \t");
  if (a == std::string::npos) return "";
  return text.substr(a, text.find_last_not_of(" \t") - a + 1);
}

// Whether a file (relative to the dataroot) is LiDAR the output must not share: under
// samples/LIDAR_TOP* or sweeps/LIDAR_TOP*.
bool UnderLidarFolder(const fs::path& relative) {
  auto it = relative.begin();
  if (it == relative.end() || (*it != "samples" && *it != "sweeps")) return false;
  ++it;
  return it != relative.end() && it->string().rfind("LIDAR_TOP", 0) == 0;
}

struct FileJob {
  std::size_t scene = 0;
  const NuScenesSweep* sweep = nullptr;
  std::string name;  // the file's name, without its folder: seeds its stream
};

Json StatsJson(const FogRootBeta& b, const FogOptions& model) {
  const FogStats& s = b.stats;
  const std::uint64_t lidar_in = s.points_in - s.passed_radar;
  const std::uint64_t beyond = lidar_in - s.dropped_near;
  const auto share = [](std::uint64_t a, std::uint64_t of) {
    return of == 0 ? 0.0 : static_cast<double>(a) / static_cast<double>(of);
  };
  const std::uint64_t lidar_out = s.kept + s.cloud_scatter + s.random_scatter;
  Json r_max = Json::object();
  for (const double i : {0.0, 5.5, 12.0, 50.0, 100.0, 255.0}) {
    r_max[fmt::format("{}", i)] =
        FogMaxRange(FormulaIntensity(i, model.intensity), b.beta, model.noise_floor, model.gain);
  }
  return Json{{"beta", b.beta},
              {"folder", b.folder},
              {"thesis_visibility_m", ThesisVisibility(b.beta)},
              {"r_max_m_at_nominal_beta", r_max},
              {"mean_beta", beyond == 0 ? b.beta : s.beta_sum / static_cast<double>(beyond)},
              {"points_in", s.points_in},
              {"radar_passed", s.passed_radar},
              {"dropped_near", s.dropped_near},
              {"kept_attenuated", s.kept},
              {"lost", s.lost},
              {"cloud_scatter", s.cloud_scatter},
              {"random_scatter", s.random_scatter},
              {"points_out", s.points_out()},
              {"kept_share_of_lidar_in", share(s.kept, lidar_in)},
              {"kept_share_beyond_near_drop", share(s.kept, beyond)},
              {"mean_intensity_in", lidar_in == 0 ? 0.0 : s.intensity_in_sum / static_cast<double>(lidar_in)},
              {"mean_intensity_out", lidar_out == 0 ? 0.0 : s.intensity_out_sum / static_cast<double>(lidar_out)},
              {"files_linked", b.mirror.linked},
              {"files_copied", b.mirror.copied},
              {"symlinks", b.mirror.symlinks}};
}

}  // namespace

KeyFramePictures ParseKeyFramePictures(const std::string& name, const std::string& what) {
  if (name == "none") return KeyFramePictures::kNone;
  if (name == "middle") return KeyFramePictures::kMiddle;
  if (name == "all") return KeyFramePictures::kAll;
  throw InputError(what + " " + name + ": must be none, middle (each scene's middle key frame) or all");
}

std::vector<double> ParseBetaList(const std::string& text, const std::string& what) {
  const std::string prefix = what + " " + text + ": ";
  if (Trimmed(text).empty()) throw InputError(prefix + "an empty list (give fog densities in 1/m, e.g. 0.05,0.1)");
  std::vector<double> betas;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = text.find(',', start);
    const std::string item =
        Trimmed(text.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (item.empty()) throw InputError(prefix + "an empty item");
    errno = 0;
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    const bool plain = item.find_first_not_of("0123456789.eE+-") == std::string::npos;
    if (!plain || end != item.c_str() + item.size() || errno == ERANGE) {
      throw InputError(prefix + "'" + item + "' is not a number");
    }
    if (!(v > 0.0) || !std::isfinite(v)) {
      throw InputError(prefix + item + ": a fog density must be > 0 [1/m] (0.05 is visibility 50 m)");
    }
    if (std::find(betas.begin(), betas.end(), v) != betas.end()) {
      throw InputError(prefix + item + " is given twice");
    }
    betas.push_back(v);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return betas;
}

std::string BetaFolder(double beta) {
  return fmt::format("beta_{}", beta);
}

FogRootReport FogDataroot(const FogRootOptions& options, const FogRootProgress& progress) {
  // Everything that can be checked before writing.
  if (options.betas.empty()) throw InputError("--beta: an empty list");
  for (std::size_t i = 0; i < options.betas.size(); ++i) {
    FogOptions model = options.model;
    model.beta = options.betas[i];
    CheckFogOptions(model, "--beta " + fmt::format("{}", options.betas[i]));
    for (std::size_t j = 0; j < i; ++j) {
      if (options.betas[j] == options.betas[i]) {
        throw InputError("--beta " + fmt::format("{}", options.betas[i]) + ": given twice");
      }
    }
  }
  if (options.jobs < 1) throw InputError("--jobs " + std::to_string(options.jobs) + ": must be >= 1");
  const fs::path input = fs::absolute(options.input).lexically_normal();
  fs::path out = fs::absolute(options.out).lexically_normal();
  if (out.filename().empty()) out = out.parent_path();  // a trailing separator
  CheckDerivedRoot(input, out, kFogMarker);
  const NuScenesDataset dataset(input, options.version);
  const std::vector<std::string> names = options.scenes.empty() ? dataset.SceneNames() : options.scenes;
  {
    std::set<std::string> seen;
    for (const std::string& s : names) {
      if (!seen.insert(s).second) throw InputError("--scene " + s + ": given twice");
    }
  }
  std::vector<NuScenesScene> scenes;
  std::vector<FileJob> jobs;
  std::vector<std::size_t> scene_files(names.size(), 0);
  for (const std::string& name : names) {
    // A missing file fails its scene when it is read, not the whole run.
    scenes.push_back(dataset.Scene(name, "LIDAR_TOP", /*require_files=*/false));
  }
  std::set<fs::path> fogged;  // relative to the dataroot
  for (std::size_t s = 0; s < scenes.size(); ++s) {
    for (const NuScenesSweep& sweep : scenes[s].sweeps) {
      if (sweep.channel != "LIDAR_TOP") continue;
      const fs::path relative = fs::path(sweep.filename).lexically_normal();
      if (relative.is_absolute() || relative.empty() || *relative.begin() == "..") {
        throw InputError(sweep.file.string() + ": sample_data '" + sweep.token +
                         "' has a filename outside the dataroot");
      }
      if (!fogged.insert(relative).second) {
        throw InputError(sweep.file.string() + ": listed twice in sample_data (a second time by '" + sweep.token +
                         "')");
      }
      jobs.push_back(FileJob{s, &sweep, relative.filename().string()});
      ++scene_files[s];
    }
  }
  if (jobs.empty()) {
    throw InputError(input.string() + ": no LIDAR_TOP sweeps in " +
                     (options.scenes.empty() ? "any scene" : "the chosen scene(s)") + " of " + options.version +
                     " (nothing to fog)");
  }

  FogRootReport report;
  StagedFolder staged(out);
  const fs::path& root = staged.staging();
  try {
    // The shared files, once per beta; the LiDAR folders' files are ours to write (or to leave out).
    const auto skip = [&](const fs::path& relative) {
      return UnderLidarFolder(relative) || fogged.count(relative.lexically_normal()) > 0 ||
             relative == fs::path(kFogMarker);
    };
    for (const double beta : options.betas) {
      FogRootBeta b;
      b.beta = beta;
      b.folder = BetaFolder(beta);
      b.mirror = MirrorDataroot(input, root / b.folder, skip);
      std::set<fs::path> parents;
      for (const fs::path& f : fogged) parents.insert((root / b.folder / f).parent_path());
      for (const fs::path& p : parents) {
        std::error_code ec;
        fs::create_directories(p, ec);
        if (ec) throw InputError(p.string() + ": cannot create: " + ec.message());
      }
      report.betas.push_back(b);
    }

    // Every file read once and fogged at every beta; per-file statistics, summed in file order
    // afterwards over the scenes that did not fail, so the sums depend neither on --jobs nor on
    // which scenes failed. A file that cannot be read, fogged or written fails its scene: the
    // scene's files not yet started are skipped, and once its last file is done what it wrote
    // goes, in every beta. Its error is that of its first failing file in file order (files are
    // started in order, so every file before one that failed has been started and is waited for).
    const std::size_t nb = options.betas.size();
    std::vector<FogStats> per_file(jobs.size() * nb);
    struct SceneState {
      std::size_t left = 0;  // files not yet done (or skipped)
      bool failed = false;
      std::size_t error_at = 0;  // the file (or jobs.size(): the pictures) the error is of
      std::string error;
      std::vector<fs::path> pictures;  // relative to root
    };
    std::vector<SceneState> state(names.size());
    for (std::size_t s = 0; s < names.size(); ++s) state[s].left = scene_files[s];
    std::vector<std::vector<std::size_t>> scene_jobs(names.size());
    for (std::size_t i = 0; i < jobs.size(); ++i) scene_jobs[jobs[i].scene].push_back(i);
    std::atomic<std::size_t> next{0};
    std::size_t done = 0;
    std::mutex mutex;   // guards state, done, fatal and the progress calls
    std::string fatal;  // an error that is no scene's own: nothing is published
    const auto fail = [&](std::size_t s, std::size_t at, const std::string& what) {  // under 'mutex'
      SceneState& st = state[s];
      if (!st.failed || at < st.error_at) {
        st.error_at = at;
        st.error = staged.AtFinalPlace(what);
      }
      st.failed = true;
    };

    LidarBevStyle style;
    style.pixels = 640;
    style.half_width_m = 50.0;
    style.intensity_label = std::string("intensity 0..255 (fog model fed ") +
                            (options.model.intensity == FogIntensity::kRaw ? "raw 0..255" : "unit I/255") + ")";
    // The pictures of a scene whose files are all fogged: the clear sweep and each beta's, side by
    // side. Each picture is listed before it is written, so a failure leaves nothing unlisted.
    const auto pictures = [&](std::size_t s, std::vector<fs::path>& written) {
      std::vector<const NuScenesSweep*> keys;
      for (const std::size_t i : scene_jobs[s]) {
        if (jobs[i].sweep->key_frame) keys.push_back(jobs[i].sweep);
      }
      if (keys.empty()) return;
      if (options.pictures == KeyFramePictures::kMiddle) keys = {keys[keys.size() / 2]};
      std::vector<std::vector<LidarPoint>> clouds(nb + 1);
      for (const NuScenesSweep* key : keys) {
        std::vector<const std::vector<LidarPoint>*> shown;
        std::vector<std::string> captions;
        ReadLidarPcdBin(key->file, clouds[0]);
        shown.push_back(&clouds[0]);
        captions.push_back(fmt::format("clear, {} t={}", names[s], key->stamp_us));
        for (std::size_t k = 0; k < nb; ++k) {
          ReadLidarPcdBin(root / report.betas[k].folder / fs::path(key->filename).lexically_normal(), clouds[k + 1]);
          shown.push_back(&clouds[k + 1]);
          captions.push_back(fmt::format("beta {} /m (visibility {:.1f} m), {}", options.betas[k],
                                         ThesisVisibility(options.betas[k]),
                                         FogIntensityName(options.model.intensity)));
        }
        const fs::path picture = fs::path("parmg_fog") / (names[s] + "_" + key->token + ".png");
        std::error_code ec;
        fs::create_directories(root / picture.parent_path(), ec);
        if (ec) throw InputError((root / picture.parent_path()).string() + ": cannot create: " + ec.message());
        written.push_back(picture);
        WriteLidarBevMontage(root / picture, shown, captions, style);
      }
    };
    // A scene whose files are all done (from the thread that did its last one; no other touches
    // its state or its files any more).
    const auto finish = [&](std::size_t s) {
      SceneState& st = state[s];
      if (!st.failed && options.pictures != KeyFramePictures::kNone) {
        try {
          pictures(s, st.pictures);
        } catch (const std::exception& e) {
          const std::lock_guard<std::mutex> lock(mutex);
          fail(s, jobs.size(), e.what());
        }
      }
      std::string cannot_remove;
      if (st.failed) {
        // No half scene: a loader fails on its missing files rather than reading clear LiDAR.
        std::error_code ec;
        for (const std::size_t i : scene_jobs[s]) {
          for (const FogRootBeta& b : report.betas) {
            const fs::path f = root / b.folder / fs::path(jobs[i].sweep->filename).lexically_normal();
            if (!fs::remove(f, ec) && ec && cannot_remove.empty()) cannot_remove = f.string() + ": " + ec.message();
          }
        }
        for (const fs::path& p : st.pictures) {
          if (!fs::remove(root / p, ec) && ec && cannot_remove.empty())
            cannot_remove = (root / p).string() + ": " + ec.message();
        }
        st.pictures.clear();
      }
      const std::lock_guard<std::mutex> lock(mutex);
      if (!cannot_remove.empty() && fatal.empty()) {
        fatal = "scene " + names[s] + " failed (" + st.error + ") and its files cannot be removed: " + cannot_remove;
      }
      if (st.failed) {
        if (progress.failed) progress.failed(names[s], st.error);
      } else if (progress.scene) {
        progress.scene(names[s], scene_files[s]);
      }
    };
    const auto work = [&]() {
      std::vector<Fogger> foggers;
      for (const double beta : options.betas) {
        FogOptions model = options.model;
        model.beta = beta;
        foggers.emplace_back(model);
      }
      std::vector<LidarPoint> in, fog;
      for (;;) {
        const std::size_t i = next++;
        if (i >= jobs.size()) return;
        const FileJob& job = jobs[i];
        bool skipped = false;
        {
          const std::lock_guard<std::mutex> lock(mutex);
          skipped = state[job.scene].failed;
        }
        if (!skipped) {
          try {
            ReadLidarPcdBin(job.sweep->file, in);
            for (std::size_t k = 0; k < nb; ++k) {
              foggers[k].Apply(in, job.name, fog, per_file[i * nb + k]);
              WriteLidarPcdBin(root / report.betas[k].folder / fs::path(job.sweep->filename).lexically_normal(), fog);
            }
          } catch (const std::exception& e) {
            const std::lock_guard<std::mutex> lock(mutex);
            fail(job.scene, i, e.what());
          }
        }
        bool last = false;
        {
          const std::lock_guard<std::mutex> lock(mutex);
          ++done;
          if (progress.file) progress.file(done, jobs.size());
          last = --state[job.scene].left == 0;
        }
        if (last) finish(job.scene);
      }
    };
    const auto threads =
        static_cast<std::size_t>(std::min<std::size_t>(static_cast<std::size_t>(options.jobs), jobs.size()));
    if (threads <= 1) {
      work();
    } else {
      std::vector<std::thread> pool;
      for (std::size_t t = 0; t < threads; ++t) pool.emplace_back(work);
      for (std::thread& t : pool) t.join();
    }
    if (!fatal.empty()) throw InputError(fatal);
    for (std::size_t i = 0; i < jobs.size(); ++i) {
      if (state[jobs[i].scene].failed) continue;
      ++report.files;
      if (jobs[i].sweep->key_frame) ++report.key_frames;
      for (std::size_t k = 0; k < nb; ++k) report.betas[k].stats += per_file[i * nb + k];
    }
    for (std::size_t s = 0; s < names.size(); ++s) {
      if (state[s].failed) {
        report.failed.emplace_back(names[s], state[s].error);
      } else {
        report.scenes.push_back(names[s]);
        report.pictures.insert(report.pictures.end(), state[s].pictures.begin(), state[s].pictures.end());
      }
    }

    // The marker and summary, last: its presence says the output is whole (every scene listed
    // under "scenes" fogged in every beta; those under "failed" left out).
    Json summary{{"command", "parmg fog"},
                 {"input", input.string()},
                 {"version", options.version},
                 {"seed", options.model.seed},
                 {"intensity", FogIntensityName(options.model.intensity)},
                 {"model",
                  {{"noise_floor_n", options.model.noise_floor},
                   {"gain_g", options.model.gain},
                   {"near_drop_m", options.model.near_drop_m},
                   {"randomized_beta", options.model.randomize_beta},
                   {"random_scatter_share", options.model.random_scatter_share},
                   {"attenuation", "one way, I exp(-beta d), as the reference code"}}},
                 {"scenes", report.scenes},
                 {"failed", Json::array()},
                 {"lidar_files", report.files},
                 {"key_frames", report.key_frames},
                 {"betas", Json::array()},
                 {"pictures", Json::array()}};
    for (const auto& [scene, error] : report.failed) summary["failed"].push_back({{"scene", scene}, {"error", error}});
    for (const FogRootBeta& b : report.betas) summary["betas"].push_back(StatsJson(b, options.model));
    for (const fs::path& p : report.pictures) summary["pictures"].push_back(p.string());
    WriteFileAtomically(root / kFogMarker, [&](std::ostream& o) { o << summary.dump(2) << "\n"; });
    staged.Commit();
  } catch (const InputError& e) {
    throw InputError(staged.AtFinalPlace(e.what()));
  }
  return report;
}

}  // namespace parmg::lidar
