// SPDX-License-Identifier: BSD-3-Clause
#include "map_batch.hpp"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <ctime>
#include <fstream>
#include <iostream>
#include <optional>
#include <set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "exit_codes.hpp"
#include "parmg/core/error.hpp"
#include "parmg/io/lidar_reference.hpp"
#include "parmg/io/map_writers.hpp"
#include "parmg/io/navtech_polar.hpp"
#include "parmg/pipeline/fingerprint.hpp"

namespace parmg::cli {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

// File names and errors may hold bytes that are not UTF-8: written replaced, never a throw.
std::string Dumped(const Json& j) {
  return j.dump(2, ' ', false, Json::error_handler_t::replace) + "\n";
}

std::string HostName() {
  std::array<char, 256> name{};
  if (::gethostname(name.data(), name.size() - 1) != 0 || name[0] == '\0') return "unknown";
  return name.data();
}

// Now in UTC, ISO 8601 to the second: 2026-12-16T22:51:03Z.
std::string UtcNow() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  ::gmtime_r(&now, &utc);
  std::array<char, 32> text{};
  std::strftime(text.data(), text.size(), "%Y-%m-%dT%H:%M:%SZ", &utc);
  return text.data();
}

Json ShardJson(const Shard& shard) {
  return shard.all() ? Json(nullptr) : Json(shard.Text());
}

// The file as JSON, or null when it is missing or not JSON.
Json ReadJson(const fs::path& path) {
  std::ifstream file(path);
  if (!file) return nullptr;
  try {
    return Json::parse(file);
  } catch (const nlohmann::json::exception&) {
    return nullptr;
  }
}

// A staging folder of 'scene' whose process runs: on this host, checked by its pid; on another
// host (its marker says which), taken as running, since no process there can be checked from here.
std::optional<Json> LiveRun(const fs::path& out, const std::string& scene) {
  const std::string prefix = "." + scene + ".partial.";
  const std::string here = HostName();
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(out, ec)) {
    const std::string file = e.path().filename().string();
    if (file.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string rest = file.substr(prefix.size());
    const std::size_t dot = rest.find('.');
    if (dot == 0 || dot == std::string::npos || dot > 9 || rest.find_first_not_of("0123456789") != dot) continue;
    const auto pid = static_cast<pid_t>(std::stol(rest.substr(0, dot)));
    const Json marker = ReadJson(RunMarkerPath(e.path()));
    const std::string host = marker.is_object() ? marker.value("host", "") : "";
    const bool checked = host.empty() || host == here;
    if (checked && !ProcessRuns(pid)) continue;  // a killed run's leftover: the next run removes it
    const Json started = marker.is_object() && marker.contains("started") ? marker["started"] : Json(nullptr);
    return Json{{"host", host.empty() ? here : host},
                {"pid", pid},
                {"started", started},
                {"checked", checked},
                {"staging", file}};
  }
  return std::nullopt;
}

std::string Detail(const Json& scene) {
  return scene["detail"].is_string() ? scene["detail"].get<std::string>() : "";
}

// One scene's state in 'request.out' (docs/map-outputs.md, "Status"): running, done, failed,
// outdated or missing, with what explains it.
Json SceneStatus(const StatusRequest& request, const SceneJob& job) {
  std::string name = job.first;
  std::string read_error;
  std::optional<pipeline::Fingerprint> fingerprint;
  try {
    const pipeline::SceneInput in = job.second();
    name = in.name;
    pipeline::SceneExtras extras;
    request.sources->AttachReference(in, extras);  // as the run made it (map_command.cpp)
    fingerprint = pipeline::SceneFingerprint(in, *request.config, request.run, extras);
  } catch (const std::exception& e) {
    read_error = e.what();
  }
  Json s = {{"scene", name}, {"state", ""}, {"detail", nullptr}, {"failure", nullptr}, {"run", nullptr}};
  const auto set = [&s](const char* state, const std::string& detail) {
    s["state"] = state;
    if (!detail.empty()) s["detail"] = detail;
  };
  if (const std::optional<Json> run = LiveRun(request.out, name)) {
    set("running", fmt::format("pid {} on {}{}, since {}", (*run)["pid"].get<int>(), (*run)["host"].get<std::string>(),
                               (*run)["checked"].get<bool>() ? "" : " (another host: not checked)",
                               (*run)["started"].is_string() ? (*run)["started"].get<std::string>() : "?"));
    s["run"] = *run;
    return s;
  }
  std::error_code ec;
  const fs::path dir = request.out / name;
  const bool published = fs::is_directory(dir, ec);
  const std::string why = fingerprint && published ? WhyOutdated(dir / "summary.json", *fingerprint, *request.config)
                                                   : std::string("not mapped");
  if (fingerprint && published && why.empty()) {
    set("done", "");
    return s;
  }
  // A failure since the outputs in place were published (or with none in place).
  const fs::path record = FailureRecordPath(request.out, name);
  if (fs::is_regular_file(record, ec)) {
    const auto summary_time = fs::last_write_time(dir / "summary.json", ec);
    const bool since = !published || ec || fs::last_write_time(record, ec) >= summary_time;
    if (since) {
      const Json failure = ReadJson(record);
      if (failure.is_object()) {
        set("failed", fmt::format("{} ({}, pid {}, {})", failure.value("error", "?"), failure.value("host", "?"),
                                  failure.value("pid", 0), failure.value("time", "?")));
        s["failure"] = failure;
      } else {
        set("failed", record.string() + ": not a failure record (not JSON)");
      }
      return s;
    }
  }
  if (!fingerprint) {
    set("failed", "the input cannot be read: " + read_error);
  } else if (published) {
    set("outdated", why);
  } else {
    set("missing", "");
  }
  return s;
}

}  // namespace

std::string Shard::Text() const {
  return std::to_string(index) + "/" + std::to_string(count);
}

Shard ParseShard(const std::string& value) {
  const auto bad = [&value](const std::string& what) {
    return InputError("--shard " + (value.empty() ? std::string("''") : value) + ": " + what);
  };
  const std::size_t slash = value.find('/');
  if (slash == std::string::npos || value.find('/', slash + 1) != std::string::npos)
    throw bad("expected K/N, this run's shard K (from 0) of N (e.g. --shard 0/32)");
  const auto number = [&](const std::string& text, const char* which) {
    if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos)
      throw bad(fmt::format("{} must be a whole number from 0 (e.g. --shard 0/32), not '{}'", which, text));
    const std::size_t digits = text.find_first_not_of('0');
    if (digits != std::string::npos && text.size() - digits > 7)
      throw bad(fmt::format("{} must be at most {}", which, kMaxShards));
    return digits == std::string::npos ? std::size_t{0} : static_cast<std::size_t>(std::stoul(text));
  };
  Shard shard;
  shard.index = number(value.substr(0, slash), "K");
  shard.count = number(value.substr(slash + 1), "N");
  if (shard.count == 0) throw bad("N, the number of shards, must be at least 1");
  if (shard.count > kMaxShards) throw bad(fmt::format("N must be at most {}", kMaxShards));
  if (shard.index >= shard.count)
    throw bad(fmt::format("K must be less than N: the shards of {} are 0 to {}", shard.count, shard.count - 1));
  return shard;
}

std::vector<SceneJob> ShardOf(const std::vector<SceneJob>& jobs, const Shard& shard) {
  std::vector<std::string> names;
  names.reserve(jobs.size());
  for (const SceneJob& job : jobs) names.push_back(job.first);
  std::sort(names.begin(), names.end());  // std::string's order: by byte value, as LC_ALL=C sort
  names.erase(std::unique(names.begin(), names.end()), names.end());
  std::set<std::string> taken;
  for (std::size_t i = shard.index; i < names.size(); i += shard.count) taken.insert(names[i]);
  std::vector<SceneJob> out;
  for (const SceneJob& job : jobs) {
    if (taken.erase(job.first) == 1) out.push_back(job);
  }
  return out;
}

fs::path FailureRecordPath(const fs::path& out, const std::string& scene) {
  return out / (scene + ".failed.json");
}

void WriteFailureRecord(const fs::path& out, const std::string& scene, const std::string& error, const Shard& shard,
                        const std::string& input, const std::string& digest) {
  // A --scene value that names no scene may be any text: never a path out of the folder.
  if (scene.empty() || scene == "." || scene == ".." || scene.find('/') != std::string::npos)
    throw InputError("'" + scene + "': not a scene name a file can be named after");
  const Json record = {{"schema", "parmg.map-failure/1"},
                       {"scene", scene},
                       {"error", error},
                       {"time", UtcNow()},
                       {"host", HostName()},
                       {"pid", ::getpid()},
                       {"parmg_version", pipeline::ParmgVersion()},
                       {"shard", ShardJson(shard)},
                       {"input", input},
                       {"fingerprint", digest.empty() ? Json(nullptr) : Json(digest)}};
  WriteFileAtomically(FailureRecordPath(out, scene), [&](std::ostream& o) { o << Dumped(record); });
}

void RemoveFailureRecord(const fs::path& out, const std::string& scene) {
  std::error_code ec;
  fs::remove(FailureRecordPath(out, scene), ec);
}

fs::path RunMarkerPath(const fs::path& staging) {
  return staging / ".parmg-run.json";
}

void WriteRunMarker(const fs::path& staging, const Shard& shard) {
  const Json marker = {{"host", HostName()}, {"pid", ::getpid()}, {"started", UtcNow()}, {"shard", ShardJson(shard)}};
  WriteFileAtomically(RunMarkerPath(staging), [&](std::ostream& o) { o << Dumped(marker); });
}

int PrintStatus(const StatusRequest& request, const std::vector<SceneJob>& jobs) {
  std::vector<Json> scenes;
  for (const SceneJob& job : jobs) scenes.push_back(SceneStatus(request, job));
  std::sort(scenes.begin(), scenes.end(),
            [](const Json& a, const Json& b) { return a["scene"].get<std::string>() < b["scene"].get<std::string>(); });
  const std::array<const char*, 5> states = {"done", "outdated", "failed", "running", "missing"};
  Json totals = {{"scenes", scenes.size()}};
  for (const char* state : states) totals[state] = 0;
  for (const Json& s : scenes)
    totals[s["state"].get<std::string>()] = totals[s["state"].get<std::string>()].get<int>() + 1;
  const bool complete = totals["done"].get<std::size_t>() == scenes.size();

  if (request.json) {
    const Json status = {{"schema", "parmg.map-status/1"},
                         {"input", request.input.string()},
                         {"out", request.out.string()},
                         {"shard", ShardJson(request.shard)},
                         {"complete", complete},
                         {"totals", totals},
                         {"scenes", scenes}};
    std::cout << Dumped(status);
  } else {
    std::size_t scene_width = 5, state_width = 5;
    for (const Json& s : scenes) {
      scene_width = std::max(scene_width, s["scene"].get<std::string>().size());
      state_width = std::max(state_width, s["state"].get<std::string>().size());
    }
    const auto row = [&](const std::string& scene, const std::string& state, const std::string& detail) {
      std::string line = fmt::format("{:<{}}  {:<{}}  {}", scene, scene_width, state, state_width, detail);
      line.erase(line.find_last_not_of(' ') + 1);
      std::cout << line << "\n";
    };
    if (!scenes.empty()) row("scene", "state", "detail");
    for (const Json& s : scenes) row(s["scene"].get<std::string>(), s["state"].get<std::string>(), Detail(s));
    std::string line;
    for (const char* state : states) {
      const int n = totals[state].get<int>();
      if (n > 0 || std::string(state) == "done") line += fmt::format("{}{} {}", line.empty() ? "" : ", ", state, n);
    }
    line += fmt::format(" of {}", scenes.size());
    if (!request.shard.all()) line += " (shard " + request.shard.Text() + ")";
    std::cout << line << "\n";
  }
  return complete ? 0 : app::kExitNotAllDone;
}

}  // namespace parmg::cli
