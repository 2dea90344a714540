// SPDX-License-Identifier: BSD-3-Clause
// Determinism in one place: a simulated dataroot of two scenes (the first is the demo's scene),
// mapped with --jobs 1 and --jobs 2, twice each, at every SIMD level this build and CPU have, gives
// the same bytes in every output file, the timing fields aside (what tools/compare-outputs, the
// comparison CI uses, ignores: summary.json "timings", metrics.csv "update_ms").
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../core/simd_levels.hpp"
#include "cli_support.hpp"
#include "files.hpp"
#include "parmg/core/simd.hpp"
#include "temp_dir.hpp"

namespace parmg::test {
namespace {

namespace fs = std::filesystem;

std::size_t FilesUnder(const fs::path& dir) {
  std::size_t n = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir)) n += e.is_regular_file() ? 1 : 0;
  return n;
}

TEST(CliDeterminism, EveryJobsCountRunAndSimdLevelWritesTheSameBytes) {
  const TempDir tmp{"determinism"};
  const fs::path data = tmp / "data";
  // Seed 1, scene 1 with the LiDAR (the simulator's random stream includes it) is what
  // `parmg demo --seed 1 --duration 2` simulates; scene 2 is another street.
  const CommandResult sim =
      RunParmg("simulate --out " + ShellQuote(data.string()) + " --scenes 2 --seed 1 --duration 2");
  ASSERT_EQ(sim.exit_code, 0) << sim.err;

  std::vector<SimdLevel> levels;
  for (const SimdLevel level : {SimdLevel::kScalar, SimdLevel::kAvx2, SimdLevel::kAvx512}) {
    if (CpuHas(level)) {
      levels.push_back(level);
    } else {
      ExpectLevelNotRequired(level);  // $PARMG_REQUIRE_SIMD: CI's CPU must run it
    }
  }
  std::vector<fs::path> runs;
  for (const SimdLevel level : levels) {
    ::setenv("PARMG_SIMD_LEVEL", SimdName(level), 1);
    // The level took effect: the bench names the kernels that ran.
    const CommandResult bench = RunParmg("bench --json --frames 1 --resolution 1 --no-peers");
    ASSERT_EQ(bench.exit_code, 0) << bench.err;
    EXPECT_EQ(nlohmann::json::parse(bench.out)["simd"], SimdName(level));
    for (const int jobs : {1, 2}) {
      for (const int run : {1, 2}) {
        const fs::path out =
            tmp / (std::string(SimdName(level)) + "-jobs" + std::to_string(jobs) + "-" + std::to_string(run));
        const CommandResult r = RunParmg("map " + ShellQuote(data.string()) + " --out " + ShellQuote(out.string()) +
                                         " --jobs " + std::to_string(jobs) + " --frames-3d");
        EXPECT_EQ(r.exit_code, 0) << out << "\n" << r.err;
        runs.push_back(out);
      }
    }
  }
  // A level that is not one is refused, before anything runs (it would otherwise mean "no cap").
  ::setenv("PARMG_SIMD_LEVEL", "avx-2", 1);
  const CommandResult bad =
      RunParmg("map " + ShellQuote(data.string()) + " --out " + ShellQuote((tmp / "bad").string()));
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("PARMG_SIMD_LEVEL=avx-2: expected scalar, avx2 or avx512"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(tmp / "bad"));
  ::unsetenv("PARMG_SIMD_LEVEL");
  ASSERT_GE(runs.size(), 4U);

  // Both scenes are complete and every kind of output is there.
  const fs::path& reference = runs.front();
  for (const char* scene : {"scene-0001", "scene-0002"}) {
    for (const char* file : {"summary.json", "metrics.csv", "final.npy", "final.png", "final.pgm", "final.yaml",
                             "final.pcd", "final.bt", "final.ot", "final.gridmap.gz", "final_visible_truth.npy"}) {
      EXPECT_TRUE(fs::is_regular_file(reference / scene / file)) << scene << "/" << file;
    }
  }
  const std::size_t files = FilesUnder(reference);
  EXPECT_GT(files, 60U);
  for (std::size_t i = 1; i < runs.size(); ++i) {
    const CommandResult c = CompareOutputs(reference, runs[i], tmp.path());
    EXPECT_EQ(c.exit_code, 0) << runs[i].filename() << " differs from " << reference.filename() << ":\n" << c.out;
    EXPECT_NE(c.out.find("compare-outputs: " + std::to_string(files) + " files, 0 differ"), std::string::npos) << c.out;
  }
  std::cout << runs.size() << " runs (" << levels.size() << " SIMD levels × --jobs 1, 2 × twice), " << files
            << " files each, the same bytes\n";

  // The comparison sees a difference: one byte of one file of a copy.
  const fs::path tampered = tmp / "tampered";
  fs::copy(reference, tampered, fs::copy_options::recursive);
  const fs::path victim = tampered / "scene-0002" / "final.ot";
  std::string bytes = Slurp(victim);
  ASSERT_GT(bytes.size(), 100U);
  bytes[bytes.size() - 7] = static_cast<char>(bytes[bytes.size() - 7] ^ 1);
  std::ofstream(victim, std::ios::binary | std::ios::trunc) << bytes;
  const CommandResult c = CompareOutputs(reference, tampered, tmp.path());
  EXPECT_EQ(c.exit_code, 1) << c.out;
  EXPECT_NE(c.out.find("differs: scene-0002/final.ot"), std::string::npos) << c.out;
  EXPECT_NE(c.out.find(std::to_string(files) + " files, 1 differ"), std::string::npos) << c.out;

  // Nothing to compare is not "alike": two empty folders (two runs that wrote nothing), or one missing.
  fs::create_directories(tmp / "empty_a");
  fs::create_directories(tmp / "empty_b");
  const CommandResult empty = CompareOutputs(tmp / "empty_a", tmp / "empty_b", tmp.path());
  EXPECT_EQ(empty.exit_code, 1) << empty.out;
  EXPECT_NE(empty.out.find("hold no file: nothing was compared"), std::string::npos) << empty.out;
  const CommandResult missing = CompareOutputs(reference, tmp / "no_such_run", tmp.path());
  EXPECT_EQ(missing.exit_code, 1) << missing.out;
  EXPECT_NE(missing.out.find("no_such_run: no such folder"), std::string::npos) << missing.out;
}

}  // namespace
}  // namespace parmg::test
