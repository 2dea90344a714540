// SPDX-License-Identifier: BSD-3-Clause
// `parmg map --shard K/N` and `--status` (docs/map-outputs.md, "Many machines"): the shards of a
// dataroot are disjoint, cover it, are balanced and depend only on the set of scene names; shards
// mapped into one folder write the bytes of one unsharded run; a failed scene leaves a record that
// --status shows beside done, running and missing scenes, and that a good rerun removes; a bad
// --shard value is named and writes nothing.
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "files.hpp"
#include "temp_dir.hpp"

extern char** environ;

namespace parmg::test {
namespace {

namespace fs = std::filesystem;
using Names = std::vector<std::string>;

const fs::path kFixtures = PARMG_FIXTURES_DIR;
const std::string kQuick = " --set grid.resolution_m=0.5";

// The five-scene dataroot every test here starts from: scene-0001 … scene-0005.
void Simulate(const fs::path& root) {
  const CommandResult r =
      RunParmg("simulate --out " + ShellQuote(root.string()) + " --scenes 5 --duration 2 --no-lidar");
  ASSERT_EQ(r.exit_code, 0) << r.err;
}

std::string Map(const fs::path& root, const fs::path& out, const std::string& more = "") {
  return "map " + ShellQuote(root.string()) + " --out " + ShellQuote(out.string()) + kQuick + more;
}

// `--status --json` of the same command line.
nlohmann::json Status(const std::string& map, int expected_exit) {
  const CommandResult r = RunParmg(map + " --status --json");
  EXPECT_EQ(r.exit_code, expected_exit) << map << "\n" << r.err;
  try {
    return nlohmann::json::parse(r.out);
  } catch (const nlohmann::json::exception& e) {
    ADD_FAILURE() << e.what() << "\n" << r.out << r.err;
    return nlohmann::json::object();
  }
}

// The scenes a status lists, in its order.
Names ScenesOf(const nlohmann::json& status) {
  Names names;
  for (const auto& s : status.value("scenes", nlohmann::json::array())) names.push_back(s["scene"]);
  return names;
}

std::map<std::string, std::string> StatesOf(const nlohmann::json& status) {
  std::map<std::string, std::string> states;
  for (const auto& s : status.value("scenes", nlohmann::json::array())) states[s["scene"]] = s["state"];
  return states;
}

// The scenes a map run reports ("scene X: …" on stderr), sorted.
Names Reported(const std::string& err) {
  Names names;
  std::istringstream in(err);
  // "scene NAME: N scans, ..." (a Debug build's OctoMap prints "Writing N nodes ..." before it,
  // without a newline, on the same stream).
  for (std::string line; std::getline(in, line);) {
    for (std::size_t at = line.find("scene "); at != std::string::npos; at = line.find("scene ", at + 1)) {
      const std::size_t colon = line.find(": ", at + 6);
      std::size_t digits = colon == std::string::npos ? colon : colon + 2;
      while (digits != std::string::npos && digits < line.size() &&
             std::isdigit(static_cast<unsigned char>(line[digits])))
        ++digits;
      if (colon != std::string::npos && digits > colon + 2 && line.compare(digits, 6, " scans") == 0) {
        names.push_back(line.substr(at + 6, colon - at - 6));
        break;
      }
    }
  }
  std::sort(names.begin(), names.end());
  return names;
}

// Every file and folder under 'dir' with its size and time: what a command that writes nothing keeps.
std::string Snapshot(const fs::path& dir) {
  std::string out;
  std::error_code ec;
  for (const auto& e : fs::recursive_directory_iterator(dir, ec)) {
    out += e.path().string() + " " + std::to_string(e.is_regular_file() ? e.file_size() : 0) + " " +
           std::to_string(fs::last_write_time(e.path()).time_since_epoch().count()) + "\n";
  }
  return out;
}

// The first RADAR_FRONT key-frame file of a simulated scene ("scene-0003" -> …-0003__RADAR_FRONT__….pcd).
fs::path RadarFileOf(const fs::path& root, const std::string& scene) {
  std::vector<fs::path> files;
  const std::string tag = "-" + scene.substr(scene.size() - 4) + "__RADAR_FRONT__";
  for (const auto& e : fs::directory_iterator(root / "samples/RADAR_FRONT")) {
    if (e.path().filename().string().find(tag) != std::string::npos) files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files.empty() ? fs::path() : files.front();
}

void Write(const fs::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

std::string HostName() {
  std::array<char, 256> name{};
  ::gethostname(name.data(), name.size() - 1);
  return name.data();
}

// A pid no process has: a child's, once it has ended and been reaped.
pid_t EndedPid() {
  pid_t pid = 0;
  char arg0[] = "true";
  char* argv[] = {arg0, nullptr};
  if (posix_spawnp(&pid, "true", nullptr, nullptr, argv, environ) != 0) return -1;
  int status = 0;
  ::waitpid(pid, &status, 0);
  return pid;
}

class CliShard : public ::testing::Test {
 protected:
  const TempDir tmp_{"shard"};
};

TEST_F(CliShard, ShardsAreDisjointBalancedCoverEverySceneAndDependOnlyOnTheNames) {
  const fs::path root = tmp_ / "root";
  Simulate(root);
  // Which scenes each shard takes, as --status lists them (it maps nothing): the sorted names,
  // every third from K.
  const std::array<Names, 3> expected = {Names{"scene-0001", "scene-0004"}, Names{"scene-0002", "scene-0005"},
                                         Names{"scene-0003"}};
  std::array<Names, 3> shards;
  std::set<std::string> all;
  std::size_t taken = 0;
  for (int k = 0; k < 3; ++k) {
    const nlohmann::json s = Status(Map(root, tmp_ / "out", " --shard " + std::to_string(k) + "/3"), 4);
    EXPECT_EQ(s["shard"], std::to_string(k) + "/3");
    shards[k] = ScenesOf(s);
    EXPECT_EQ(shards[k], expected[k]) << "shard " << k;
    EXPECT_EQ(s["totals"]["missing"], shards[k].size());
    taken += shards[k].size();
    all.insert(shards[k].begin(), shards[k].end());
  }
  EXPECT_EQ(taken, 5U);       // disjoint …
  EXPECT_EQ(all.size(), 5U);  // … and every scene
  EXPECT_FALSE(fs::exists(tmp_ / "out")) << "--status wrote the output folder";

  // Rerun: the same. A copy whose scene table lists the scenes the other way round: the same.
  const fs::path reversed = tmp_ / "reversed";
  fs::copy(root, reversed, fs::copy_options::recursive);
  nlohmann::json scenes = nlohmann::json::parse(Slurp(reversed / "v1.0-mini/scene.json"));
  std::reverse(scenes.begin(), scenes.end());
  Write(reversed / "v1.0-mini/scene.json", scenes.dump(2));
  for (int k = 0; k < 3; ++k) {
    const std::string shard = " --shard " + std::to_string(k) + "/3";
    EXPECT_EQ(ScenesOf(Status(Map(root, tmp_ / "out", shard), 4)), shards[k]) << "rerun, shard " << k;
    EXPECT_EQ(ScenesOf(Status(Map(reversed, tmp_ / "out", shard), 4)), shards[k]) << "reversed, shard " << k;
  }
  // A --scene subset is sharded as the set it names, in any order and with repeats: 0002 0003 0005.
  const std::string subset = " --scene scene-0005 --scene scene-0002 --scene scene-0003 --scene scene-0002";
  EXPECT_EQ(ScenesOf(Status(Map(root, tmp_ / "out", subset + " --shard 0/2"), 4)), (Names{"scene-0002", "scene-0005"}));
  EXPECT_EQ(ScenesOf(Status(Map(reversed, tmp_ / "out", subset + " --shard 1/2"), 4)), (Names{"scene-0003"}));

  // And `map` maps what --status listed.
  const CommandResult r = RunParmg(Map(reversed, tmp_ / "mapped", " --shard 1/3 --jobs 2"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("shard 1/3: 2 of 5 scene(s)"), std::string::npos) << r.err;
  EXPECT_EQ(Reported(r.err), shards[1]) << r.err;
}

TEST_F(CliShard, ThreeShardsIntoOneFolderWriteTheBytesOfOneUnshardedRun) {
  const fs::path root = tmp_ / "root";
  Simulate(root);
  CommandResult r = RunParmg(Map(root, tmp_ / "one"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (int k = 0; k < 3; ++k) {
    r = RunParmg(Map(root, tmp_ / "sharded", " --shard " + std::to_string(k) + "/3"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(Reported(r.err).size(), k < 2 ? 2U : 1U) << r.err;
  }
  const CommandResult same = CompareOutputs(tmp_ / "one", tmp_ / "sharded", tmp_.path());
  EXPECT_EQ(same.exit_code, 0) << same.out;
  EXPECT_NE(same.out.find(" 0 differ"), std::string::npos) << same.out;

  // Every scene done, whichever shard mapped it; a resubmitted shard skips its scenes.
  const nlohmann::json s = Status(Map(root, tmp_ / "sharded"), 0);
  EXPECT_EQ(s["complete"], true);
  EXPECT_EQ(s["totals"]["done"], 5);
  r = RunParmg(Map(root, tmp_ / "sharded", " --shard 0/3"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("mapped 0 of 2 scene(s)"), std::string::npos) << r.out;
  r = RunParmg(Map(root, tmp_ / "sharded") + " --status");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("\ndone 5 of 5\n"), std::string::npos) << r.out;
}

TEST_F(CliShard, StatusShowsEveryStateAndAGoodRerunClearsTheFailure) {
  const fs::path root = tmp_ / "root";
  const fs::path out = tmp_ / "out";
  Simulate(root);
  // Shards 0 and 2 of 3: scene-0001, 0004 and 0003 mapped; 0002 and 0005 not.
  for (const char* shard : {" --shard 0/3", " --shard 2/3"}) ASSERT_EQ(RunParmg(Map(root, out, shard)).exit_code, 0);
  const std::string summary_before = Slurp(out / "scene-0003/summary.json");
  const std::string npy_before = Slurp(out / "scene-0003/final.npy");

  // scene-0003's radar file corrupted: its shard fails it, keeps its outputs and records why.
  const fs::path pcd = RadarFileOf(root, "scene-0003");
  ASSERT_FALSE(pcd.empty());
  const std::string good = Slurp(pcd);
  Write(pcd, good.substr(0, 100));
  CommandResult r = RunParmg(Map(root, out, " --shard 2/3"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("parmg: error: scene scene-0003: " + pcd.string() + ": "), std::string::npos) << r.err;
  EXPECT_EQ(Slurp(out / "scene-0003/summary.json"), summary_before);
  EXPECT_EQ(Slurp(out / "scene-0003/final.npy"), npy_before);
  const nlohmann::json record = nlohmann::json::parse(Slurp(out / "scene-0003.failed.json"));
  EXPECT_EQ(record["schema"], "parmg.map-failure/1");
  EXPECT_EQ(record["scene"], "scene-0003");
  EXPECT_EQ(record["error"].get<std::string>().rfind(pcd.string() + ": ", 0), 0U) << record.dump();
  EXPECT_EQ(record["shard"], "2/3");
  EXPECT_EQ(record["host"], HostName());
  EXPECT_GT(record["pid"].get<int>(), 0);
  EXPECT_TRUE(record["time"].is_string());
  EXPECT_TRUE(record["parmg_version"].is_string());
  EXPECT_TRUE(record["fingerprint"].is_string());

  // A run in progress on this host (this test process's pid), one on another host, and one a
  // killed run left (its pid ended): running, running, and what the scene's folder says.
  const auto staging = [&](const std::string& scene, pid_t pid, const std::string& host) {
    const fs::path dir = out / ("." + scene + ".partial." + std::to_string(pid) + ".0");
    fs::create_directories(dir);
    Write(dir / ".parmg-run.json",
          nlohmann::json{{"host", host}, {"pid", pid}, {"started", "2026-12-16T10:00:00Z"}}.dump());
    return dir;
  };
  const fs::path live = staging("scene-0002", ::getpid(), HostName());
  const fs::path remote = staging("scene-0004", 4242, "node-elsewhere-17");
  const pid_t ended = EndedPid();
  ASSERT_GT(ended, 0);
  staging("scene-0001", ended, HostName());

  const std::string before = Snapshot(out);
  r = RunParmg(Map(root, out) + " --status");
  EXPECT_EQ(r.exit_code, 4) << r.err;
  EXPECT_EQ(Snapshot(out), before) << "--status wrote something";
  const std::string table = r.out;
  EXPECT_NE(table.find("scene       state    detail\n"), std::string::npos) << table;
  EXPECT_NE(table.find("scene-0001  done\n"), std::string::npos) << table;
  EXPECT_NE(table.find("scene-0002  running  pid " + std::to_string(::getpid()) + " on " + HostName() +
                       ", since 2026-12-16T10:00:00Z\n"),
            std::string::npos)
      << table;
  EXPECT_NE(table.find("scene-0003  failed   " + pcd.string() + ": "), std::string::npos) << table;
  EXPECT_NE(table.find("scene-0004  running  pid 4242 on node-elsewhere-17 (another host: not checked)"),
            std::string::npos)
      << table;
  EXPECT_NE(table.find("scene-0005  missing\n"), std::string::npos) << table;
  EXPECT_NE(table.find("\ndone 1, failed 1, running 2, missing 1 of 5\n"), std::string::npos) << table;

  nlohmann::json s = Status(Map(root, out), 4);
  EXPECT_EQ(s["schema"], "parmg.map-status/1");
  EXPECT_EQ(s["complete"], false);
  EXPECT_EQ(s["shard"], nullptr);
  EXPECT_EQ(
      s["totals"],
      (nlohmann::json{{"scenes", 5}, {"done", 1}, {"outdated", 0}, {"failed", 1}, {"running", 2}, {"missing", 1}}));
  EXPECT_EQ(StatesOf(s), (std::map<std::string, std::string>{{"scene-0001", "done"},
                                                             {"scene-0002", "running"},
                                                             {"scene-0003", "failed"},
                                                             {"scene-0004", "running"},
                                                             {"scene-0005", "missing"}}));
  EXPECT_EQ(s["scenes"][2]["failure"], record);
  EXPECT_EQ(s["scenes"][1]["run"]["checked"], true);
  EXPECT_EQ(s["scenes"][3]["run"]["checked"], false);
  EXPECT_EQ(s["scenes"][3]["run"]["host"], "node-elsewhere-17");
  EXPECT_EQ(s["scenes"][0]["detail"], nullptr);

  // The runs "end"; another config: the mapped scenes are outdated and say why.
  fs::remove_all(live);
  fs::remove_all(remote);
  s = Status(Map(root, out, " --set grid.resolution_m=1 --scene scene-0001 --scene scene-0004"), 4);
  EXPECT_EQ(StatesOf(s), (std::map<std::string, std::string>{{"scene-0001", "outdated"}, {"scene-0004", "outdated"}}));
  EXPECT_EQ(s["scenes"][0]["detail"], "the configuration changed (grid.resolution_m)");

  // The input fixed, the failed and missing shards resubmitted: the record is gone, all done.
  Write(pcd, good);
  for (const char* shard : {" --shard 1/3", " --shard 2/3"}) {
    r = RunParmg(Map(root, out, shard));
    EXPECT_EQ(r.exit_code, 0) << shard << "\n" << r.err;
  }
  EXPECT_FALSE(fs::exists(out / "scene-0003.failed.json"));
  r = RunParmg(Map(root, out) + " --status");
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("\ndone 5 of 5\n"), std::string::npos) << r.out;
  s = Status(Map(root, out, " --shard 1/3"), 0);
  EXPECT_EQ(s["complete"], true);
  EXPECT_EQ(s["totals"]["done"], 2);
}

TEST_F(CliShard, BadShardValuesAreNamedAndWriteNothing) {
  const std::string root = ShellQuote((kFixtures / "nuscenes_mini").string());
  const fs::path out = tmp_ / "out";
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"2/2", "K must be less than N: the shards of 2 are 0 to 1"},
      {"0/0", "N, the number of shards, must be at least 1"},
      {"-1/3", "K must be a whole number from 0"},
      {"a/b", "K must be a whole number from 0 (e.g. --shard 0/32), not 'a'"},
      {"1/b", "N must be a whole number from 0 (e.g. --shard 0/32), not 'b'"},
      {"1", "expected K/N"},
      {"1/2/3", "expected K/N"},
      {"/32", "K must be a whole number from 0"},  // an unset $SLURM_ARRAY_TASK_ID
      {"", "expected K/N"},
      {"0/1000001", "N must be at most 1000000"},
      {"0/99999999999999999999", "N must be at most 1000000"},
  };
  for (const auto& [value, what] : bad) {
    for (const char* status : {"", " --status"}) {
      const CommandResult r =
          RunParmg("map " + root + " --out " + ShellQuote(out.string()) + " --shard " + ShellQuote(value) + status);
      EXPECT_EQ(r.exit_code, 1) << value;
      const std::string shown = value.empty() ? "''" : value;
      EXPECT_EQ(r.err.rfind("parmg: error: --shard " + shown + ": " + what, 0), 0U) << r.err;
      EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;  // one line
      EXPECT_EQ(r.out, "") << value;
      EXPECT_FALSE(fs::exists(out)) << value;
    }
  }
  CommandResult r = RunParmg("map " + root + " --out " + ShellQuote(out.string()) + " --json");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("parmg: error: --json: only with --status"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));

  // More shards than scenes: an empty shard says so and succeeds, mapping nothing. The fixture
  // has two scenes; a sequence directory is one.
  r = RunParmg("map " + root + " --out " + ShellQuote(out.string()) + " --shard 2/3" + kQuick);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("shard 2/3: no scene (the input has 2, fewer than 3 shards): nothing to do"), std::string::npos)
      << r.err;
  EXPECT_TRUE(fs::is_empty(out));
  const std::string street = ShellQuote((kFixtures / "sequence_street").string());
  r = RunParmg("map " + street + " --out " + ShellQuote(out.string()) + " --shard 1/2" + kQuick);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("shard 1/2: no scene (the input has 1, fewer than 2 shards)"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::is_empty(out));
  r = RunParmg("map " + street + " --out " + ShellQuote(out.string()) + " --shard 0/2" + kQuick);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(out / "street/summary.json"));
  const nlohmann::json s = Status("map " + street + " --out " + ShellQuote(out.string()) + " --shard 1/2" + kQuick, 0);
  EXPECT_EQ(s["totals"]["scenes"], 0);
  EXPECT_EQ(s["complete"], true);
}

}  // namespace
}  // namespace parmg::test
