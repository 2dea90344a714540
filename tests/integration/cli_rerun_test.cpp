// SPDX-License-Identifier: BSD-3-Clause
// `parmg map` run again, killed, and out of disk: a rerun redoes exactly the scenes whose
// fingerprint changed, a killed run resumes to the bytes of an uninterrupted one, and a write error
// names the file, exits 1, leaves the previous outputs as they were and no temporary file.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/mount.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "files.hpp"
#include "temp_dir.hpp"

extern char** environ;

namespace parmg::test {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

const fs::path kFixtures = PARMG_FIXTURES_DIR;

// Every file under 'dir' whose name starts with a dot: staging folders, temporary files.
std::vector<fs::path> Hidden(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.path().filename().string().front() == '.') out.push_back(e.path());
  }
  return out;
}

// Whether 'dir' holds a staging folder now (a top-level name with a leading dot), read while a run
// renames them: no error stops the look (a folder gone mid-read counts as not there).
bool StagingNow(const fs::path& dir) {
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (it->path().filename().string().front() == '.') return true;
  }
  return false;
}

std::size_t Lines(const std::string& text, const std::string& containing) {
  std::size_t n = 0;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) n += line.find(containing) != std::string::npos ? 1 : 0;
  return n;
}

// Moves a file's modification time forward, as an edit would, keeping its bytes.
void Touch(const fs::path& file) {
  fs::last_write_time(file, fs::last_write_time(file) + 1s);
}

class CliRerun : public ::testing::Test {
 protected:
  const TempDir tmp_{"rerun"};
};

TEST_F(CliRerun, ANuScenesSceneIsRedoneExactlyWhenItsFingerprintChanges) {
  const fs::path root = tmp_ / "root";
  fs::copy(kFixtures / "nuscenes_mini", root, fs::copy_options::recursive);
  const std::string map = "map " + ShellQuote(root.string()) + " --out " + ShellQuote((tmp_ / "out").string()) +
                          " --set grid.resolution_m=0.5";
  ASSERT_EQ(RunParmg(map).exit_code, 0);
  const nlohmann::json first = nlohmann::json::parse(Slurp(tmp_ / "out/scene-fixture/summary.json"));
  ASSERT_TRUE(first["fingerprint"]["digest"].is_string());
  EXPECT_EQ(first["fingerprint"]["input"]["files"], 7 + 6);  // the seven tables and the scene's six sweeps

  // The same run: both skipped.
  CommandResult r = RunParmg(map);
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_EQ(Lines(r.err, "done already with this fingerprint, skipped"), 2U) << r.err;
  EXPECT_NE(r.out.find("mapped 0 of 2 scene(s)"), std::string::npos) << r.out;

  // Another --set: both redone, saying which key changed; the new value is in the new summary.
  r = RunParmg(map + " --set sensor_model.params.penetration=0.5");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(Lines(r.err, "recomputing: the configuration changed (sensor_model.params.penetration)"), 2U) << r.err;
  const nlohmann::json second = nlohmann::json::parse(Slurp(tmp_ / "out/scene-fixture/summary.json"));
  EXPECT_EQ(second["config"]["sensor_model"]["params"]["penetration"], 0.5);
  EXPECT_NE(second["fingerprint"]["digest"], first["fingerprint"]["digest"]);

  // One radar file of one scene edited: that scene alone.
  Touch(root / "samples/RADAR_FRONT/fixture1__RADAR_FRONT__1500000100000000.pcd");
  r = RunParmg(map + " --set sensor_model.params.penetration=0.5");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(Lines(r.err, "scene scene-fixture-turn: recomputing: the input changed"), 1U) << r.err;
  EXPECT_EQ(Lines(r.err, "scene scene-fixture: done already"), 1U) << r.err;

  // A table, which every scene reads: both; an option that changes outputs: both.
  Touch(root / "v1.0-mini/ego_pose.json");
  r = RunParmg(map + " --set sensor_model.params.penetration=0.5");
  EXPECT_EQ(Lines(r.err, "recomputing: the input changed"), 2U) << r.err;
  r = RunParmg(map + " --set sensor_model.params.penetration=0.5 --frames-3d");
  EXPECT_EQ(Lines(r.err, "recomputing: the options changed"), 2U) << r.err;
  EXPECT_TRUE(fs::exists(tmp_ / "out/scene-fixture/frames/1500000000000000.ot"));
  EXPECT_TRUE(Hidden(tmp_ / "out").empty());
}

TEST_F(CliRerun, ASequenceDirectoryIsSkippedUnderTheNameItsOutputsHave) {
  const fs::path seq = tmp_ / "my_folder";  // sequence.yaml names it "street"
  fs::copy(kFixtures / "sequence_street", seq, fs::copy_options::recursive);
  const std::string map = "map " + ShellQuote(seq.string()) + " --out " + ShellQuote((tmp_ / "out").string()) +
                          " --set grid.resolution_m=0.5";
  ASSERT_EQ(RunParmg(map).exit_code, 0);
  ASSERT_TRUE(fs::exists(tmp_ / "out/street/summary.json"));
  CommandResult r = RunParmg(map);
  EXPECT_EQ(Lines(r.err, "scene street: done already with this fingerprint, skipped"), 1U) << r.err;
  Touch(seq / "detections.csv");
  r = RunParmg(map);
  EXPECT_EQ(Lines(r.err, "scene street: recomputing: the input changed"), 1U) << r.err;
  r = RunParmg(map + " --cadence 4");
  EXPECT_EQ(Lines(r.err, "scene street: recomputing: the options changed"), 1U) << r.err;
  EXPECT_FALSE(fs::exists(tmp_ / "out/my_folder"));
}

// A child process running parmg, its output thrown away; the test is its parent, so it reaps it.
pid_t SpawnParmg(const std::vector<std::string>& args) {
  std::vector<std::string> argv_s = {PARMG_EXE};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t files;
  posix_spawn_file_actions_init(&files);
  posix_spawn_file_actions_addopen(&files, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&files, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, PARMG_EXE, &files, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&files);
  return rc == 0 ? pid : -1;
}

// The scene folders in place. A staging folder (hidden) holds its summary.json a moment before it
// is renamed into place, so it does not count: a kill in that moment leaves the scene undone.
std::size_t Published(const fs::path& out) {  // read while a run renames folders: no error stops it
  std::size_t n = 0;
  std::error_code ec;
  for (fs::directory_iterator it(out, ec), end; !ec && it != end; it.increment(ec)) {
    const bool hidden = it->path().filename().string().rfind(".", 0) == 0;
    std::error_code exists;
    n += !hidden && fs::exists(it->path() / "summary.json", exists) ? 1 : 0;
  }
  return n;
}

TEST_F(CliRerun, AKilledRunResumesToTheBytesOfAnUninterruptedOne) {
  const fs::path root = tmp_ / "root";
  ASSERT_EQ(RunParmg("simulate --out " + ShellQuote(root.string()) + " --scenes 4 --duration 3 --no-lidar").exit_code,
            0);
  const std::vector<std::string> map = {"map", root.string(), "--jobs", "2", "--set", "grid.resolution_m=0.25"};
  auto with_out = [&](const fs::path& out) {
    std::vector<std::string> a = map;
    a.insert(a.end(), {"--out", out.string()});
    return a;
  };
  const pid_t clean = SpawnParmg(with_out(tmp_ / "clean"));
  ASSERT_GT(clean, 0);
  int status = 0;
  ASSERT_EQ(waitpid(clean, &status, 0), clean);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  ASSERT_EQ(Published(tmp_ / "clean"), 4U);

  // Killed as soon as the first scene is in place and another is being written: the others are
  // part-way. (Both conditions: the scenes are equally long, so the two workers publish almost
  // together, and between a scene's publication and the next one's staging folder there is a gap
  // that a loaded machine widens; a kill there would leave nothing part-way.)
  const fs::path out = tmp_ / "killed";
  const pid_t pid = SpawnParmg(with_out(out));
  ASSERT_GT(pid, 0);
  const auto deadline = std::chrono::steady_clock::now() + 120s;
  while (!(Published(out) > 0 && StagingNow(out)) && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(1ms);
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status));
  const std::size_t done = Published(out);
  ASSERT_GE(done, 1U);
  ASSERT_LT(done, 4U) << "the kill came after the last scene: nothing to resume";
  EXPECT_FALSE(Hidden(out).empty()) << "the killed run left no staging folder: was it killed part-way?";

  const CommandResult rerun = RunParmg("map " + ShellQuote(root.string()) + " --out " + ShellQuote(out.string()) +
                                       " --jobs 2 --set grid.resolution_m=0.25");
  ASSERT_EQ(rerun.exit_code, 0) << rerun.err;
  EXPECT_EQ(Lines(rerun.err, "done already with this fingerprint, skipped"), done) << rerun.err;
  EXPECT_TRUE(Hidden(out).empty());
  const CommandResult same = CompareOutputs(tmp_ / "clean", out, tmp_.path());
  EXPECT_EQ(same.exit_code, 0) << same.out;
  // The fingerprints too (compare-outputs leaves them aside): the same input, the same run.
  for (const auto& e : fs::directory_iterator(out)) {
    const auto fp = [](const fs::path& p) { return nlohmann::json::parse(Slurp(p / "summary.json"))["fingerprint"]; };
    EXPECT_EQ(fp(e.path()), fp(tmp_ / "clean" / e.path().filename())) << e.path();
  }
}

// The outputs of a run at 0.5 m, then a run at 0.25 m that cannot write: the error, the old
// outputs untouched, no temporary file; then a rerun that can.
void ExpectWriteErrorLosesNothing(const fs::path& out, const std::string& before, const std::string& reason) {
  const std::string map = "map " + ShellQuote((kFixtures / "nuscenes_mini").string()) +
                          " --scene scene-fixture --out " + ShellQuote(out.string());
  ASSERT_EQ(RunParmg(map + " --set grid.resolution_m=2").exit_code, 0);
  const std::string before_npy = Slurp(out / "scene-fixture/final.npy");
  const CommandResult r = RunParmgAfter(before, map + " --set grid.resolution_m=0.25");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(Lines(r.err, "parmg: error:"), 1U) << r.err;
  EXPECT_EQ(Lines(r.err, "parmg: error: scene scene-fixture: " + (out / "scene-fixture").string() + "/"), 1U) << r.err;
  EXPECT_EQ(Lines(r.err, ": cannot write: " + reason), 1U) << r.err;
  EXPECT_EQ(Slurp(out / "scene-fixture/final.npy"), before_npy);
  EXPECT_TRUE(Hidden(out).empty());
}

TEST_F(CliRerun, AFileSizeLimitIsAnErrorNamingTheFileAndLosesNothing) {
  // 401 x 401 float32 cells are 643 KB, more than the limit: the first frame's .npy fails.
  ExpectWriteErrorLosesNothing(tmp_ / "out", "ulimit -f 400; ", "File too large");
  const CommandResult r =
      RunParmg("map " + ShellQuote((kFixtures / "nuscenes_mini").string()) + " --scene scene-fixture --out " +
               ShellQuote((tmp_ / "out").string()) + " --set grid.resolution_m=0.25");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(Slurp(tmp_ / "out/scene-fixture/summary.json"))["grid"]["size_cells"], 401);
}

TEST_F(CliRerun, AFullDiskIsAnErrorNamingTheFileAndLosesNothing) {
  const fs::path disk = tmp_ / "disk";
  fs::create_directories(disk);
  if (::mount("tmpfs", disk.c_str(), "tmpfs", 0, "size=1m") != 0)
    GTEST_SKIP() << "cannot mount a small tmpfs here (" << std::strerror(errno) << "): the ulimit test covers it";
  const struct Unmount {
    const fs::path& at;
    ~Unmount() { ::umount(at.c_str()); }
  } unmount{disk};
  ExpectWriteErrorLosesNothing(disk / "out", "", "No space left on device");
  // Room made: the rerun completes.
  ASSERT_EQ(::mount("tmpfs", disk.c_str(), "tmpfs", MS_REMOUNT, "size=64m"), 0) << std::strerror(errno);
  const CommandResult r =
      RunParmg("map " + ShellQuote((kFixtures / "nuscenes_mini").string()) + " --scene scene-fixture --out " +
               ShellQuote((disk / "out").string()) + " --set grid.resolution_m=0.25");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(Hidden(disk).empty());
}

}  // namespace
}  // namespace parmg::test
