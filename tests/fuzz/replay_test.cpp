// SPDX-License-Identifier: BSD-3-Clause
// Every stored fuzz input, replayed in every build (tests/fuzz/README.md): the targets of
// tests/fuzz/targets, compiled as plain functions, run on each file of tests/fuzz/corpus/<target>
// and tests/fuzz/regressions/<target>; each must be read or refused with a clean InputError (the
// oracle of harness/fuzz_target.hpp). One test per target and folder: FuzzReplay.<target>_corpus
// and FuzzReplay.<target>_regressions.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "fuzz_target.hpp"
#include "parmg/io/config_file.hpp"

namespace parmg::fuzz {
namespace {

namespace fs = std::filesystem;

const fs::path kFuzzDir = PARMG_FUZZ_DIR;

std::string Bytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::vector<fs::path> FilesIn(const fs::path& dir) {
  std::vector<fs::path> files;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return files;
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    if (e.is_regular_file() && e.path().filename() != "README.md") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

// Replays every file of 'dir' through 'body'.
void ReplayFolder(TargetBody body, const fs::path& dir, bool must_exist) {
  const std::vector<fs::path> files = FilesIn(dir);
  if (must_exist) {
    ASSERT_FALSE(files.empty()) << dir << " holds no seed: every target needs a corpus";
  }
  std::size_t accepted = 0, refused = 0;
  for (const fs::path& file : files) {
    const std::string bytes = Bytes(file);
    const Outcome outcome = Run(body, reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    if (outcome.kind == Outcome::Kind::kBug) ADD_FAILURE() << file.string() << ": " << outcome.message;
    if (outcome.kind == Outcome::Kind::kInputError) {
      std::printf("%s: refused: %s\n", file.filename().string().c_str(), outcome.message.c_str());
    }
    (outcome.kind == Outcome::Kind::kAccepted ? accepted : refused) += 1;
  }
  std::printf("%s: %zu inputs, %zu read, %zu refused\n", dir.string().c_str(), files.size(), accepted, refused);
}

class ReplayTest : public ::testing::Test {
 public:
  ReplayTest(TargetBody body, fs::path dir, bool must_exist) : body_(body), dir_(std::move(dir)), must_(must_exist) {}
  void TestBody() override { ReplayFolder(body_, dir_, must_); }

 private:
  TargetBody body_;
  fs::path dir_;
  bool must_;
};

// Every target has a source file of its name and a corpus; every corpus or regressions folder
// belongs to a target (a renamed target must take its inputs along).
TEST(FuzzTargets, NamesMatchTheirFilesAndFolders) {
  std::set<std::string> names;
  for (const auto& [name, body] : Targets()) names.insert(name);
  EXPECT_FALSE(names.empty());
  for (const std::string& name : names) {
    EXPECT_TRUE(fs::is_regular_file(kFuzzDir / "targets" / (name + ".cpp"))) << name;
    EXPECT_TRUE(fs::is_directory(kFuzzDir / "corpus" / name)) << name;
  }
  for (const char* kind : {"corpus", "regressions", "dict"}) {
    std::error_code ec;
    if (!fs::is_directory(kFuzzDir / kind, ec)) continue;
    for (const fs::directory_entry& e : fs::directory_iterator(kFuzzDir / kind)) {
      if (e.path().filename() == "README.md") continue;
      const std::string name = e.is_directory() ? e.path().filename().string() : e.path().stem().string();
      EXPECT_EQ(names.count(name), 1U) << e.path() << " belongs to no target";
    }
  }
}

// The config target's dictionary holds every part of every key of the tables, so that it does not
// fall behind a new key.
TEST(FuzzTargets, ConfigDictionaryHasEveryKey) {
  const std::string dict = Bytes(kFuzzDir / "dict" / "config_file.dict");
  ASSERT_FALSE(dict.empty());
  std::set<std::string> parts;
  const auto add = [&](const std::string& path) {
    std::size_t start = 0;
    while (true) {
      const std::size_t dot = path.find('.', start);
      parts.insert(path.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
      if (dot == std::string::npos) break;
      start = dot + 1;
    }
  };
  for (const ConfigKey& k : ConfigKeys()) add(k.path);
  for (const MountKey& k : MountKeys()) add(k.path);
  for (const std::string& part : parts) {
    EXPECT_NE(dict.find("\"" + part + "\""), std::string::npos) << "tests/fuzz/dict/config_file.dict lacks " << part;
  }
}

}  // namespace
}  // namespace parmg::fuzz

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  namespace fs = std::filesystem;
  using parmg::fuzz::ReplayTest;
  for (const auto& [name, body] : parmg::fuzz::Targets()) {
    for (const char* kind : {"corpus", "regressions"}) {
      const fs::path dir = parmg::fuzz::kFuzzDir / kind / name;
      const bool must_exist = std::string(kind) == "corpus";
      ::testing::RegisterTest(
          "FuzzReplay", (name + "_" + kind).c_str(), nullptr, nullptr, __FILE__, __LINE__,
          [body = body, dir, must_exist]() -> ::testing::Test* { return new ReplayTest(body, dir, must_exist); });
    }
  }
  return RUN_ALL_TESTS();
}
