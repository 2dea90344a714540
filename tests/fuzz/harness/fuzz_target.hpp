// SPDX-License-Identifier: BSD-3-Clause
// The fuzz targets' harness (tests/fuzz/README.md). A target is one file tests/fuzz/targets/<name>.cpp
// with one PARMG_FUZZ_TARGET(<name>) { ... } body that feeds `input` to a reader. The same body
// is built twice: as a libFuzzer executable (fuzz preset, clang, ASan + UBSan) and, compiled as a
// plain function, into the replay test of every build, which runs it on every stored input.
//
// The oracle is Run's: a body that returns, or throws an InputError of one line that starts with
// what the input was written to (the file or folder, `--set `), is fine; any other exception
// escaping the reader, an InputError that is not one line or names something else, or a read
// that breaks a Require() of the body is a bug (and a crash or a sanitizer report is one by itself).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace parmg::fuzz {

/// One input as a target reads it: selector bytes from the front, then the rest.
class Input {
 public:
  Input(const std::uint8_t* data, std::size_t size) : bytes_(reinterpret_cast<const char*>(data), size) {}

  /// The next byte (0 once the input is used up), to choose among a target's modes or files.
  std::uint8_t TakeByte();
  /// The bytes not taken.
  [[nodiscard]] std::string_view Rest() const { return bytes_.substr(taken_); }

  /// An InputError must start with one of these (the file or folder the input went to, "--set ").
  void ErrorsStartWith(std::string prefix) { error_prefixes_.push_back(std::move(prefix)); }
  [[nodiscard]] const std::vector<std::string>& error_prefixes() const { return error_prefixes_; }

 private:
  std::string_view bytes_;
  std::size_t taken_ = 0;
  std::vector<std::string> error_prefixes_;
};

/// A folder of this process for target 'name' (`<base>/parmg-fuzz-<pid>/<name>`, base $TMPDIR,
/// else /dev/shm, else the system's temporary folder), made on first use, removed at exit.
const std::filesystem::path& ScratchDir(const std::string& name);

/// Writes 'bytes' to 'path' (binary, truncating), making its folder if needed.
void WriteFile(const std::filesystem::path& path, std::string_view bytes);

/// A valid set of files (a sequence directory, a dataroot) under one folder, of which the input
/// replaces one at a time: the others stay valid so that the reader gets past them.
class Skeleton {
 public:
  /// Writes every (relative path, content) under 'root'.
  Skeleton(std::filesystem::path root, std::vector<std::pair<std::string, std::string>> files);

  [[nodiscard]] const std::filesystem::path& root() const { return root_; }
  [[nodiscard]] std::size_t size() const { return files_.size(); }
  [[nodiscard]] const std::string& name(std::size_t i) const { return files_[i].first; }

  /// While it lives, file i holds 'bytes'; its valid content comes back when it goes, however
  /// the reader left (returned or threw).
  class Replaced {
   public:
    Replaced(const Skeleton& skeleton, std::size_t i, std::string_view bytes);
    ~Replaced();
    Replaced(const Replaced&) = delete;
    Replaced& operator=(const Replaced&) = delete;

   private:
    const Skeleton& skeleton_;
    std::size_t i_;
  };
  [[nodiscard]] Replaced Replace(std::size_t i, std::string_view bytes) const { return {*this, i, bytes}; }

 private:
  std::filesystem::path root_;
  std::vector<std::pair<std::string, std::string>> files_;
};

/// A property that every input the reader accepted must have (a count, an order, finite poses);
/// a violation is a bug, which Run reports with 'what'.
void Require(bool condition, const char* what);

using TargetBody = void (*)(Input&);

/// What one input did.
struct Outcome {
  enum class Kind {
    kAccepted,    ///< The reader returned.
    kInputError,  ///< The reader refused the input as it should: an InputError of one line naming it.
    kBug,         ///< Anything else escaped, or the InputError is malformed; 'message' says what.
  };
  Kind kind = Kind::kAccepted;
  std::string message;
};

/// Runs 'body' on one input and judges the outcome (the oracle above).
Outcome Run(TargetBody body, const std::uint8_t* data, std::size_t size);

/// The libFuzzer entry's: Run, and on a bug print it (naming 'target') and abort, which libFuzzer
/// records as a crash with the input.
void RunOrAbort(TargetBody body, const char* target, const std::uint8_t* data, std::size_t size);

/// The targets compiled into this executable (the replay test has them all), by name.
std::vector<std::pair<std::string, TargetBody>>& Targets();
bool Register(const char* name, TargetBody body);

}  // namespace parmg::fuzz

// PARMG_FUZZ_TARGET(name) { ...uses `input`... }: the file's target. With PARMG_FUZZ_LIBFUZZER
// (the fuzz build) it is libFuzzer's entry point; otherwise it registers itself with Targets().
#ifdef PARMG_FUZZ_LIBFUZZER
#define PARMG_FUZZ_TARGET(name)                                                       \
  static void ParmgFuzzBody_##name(::parmg::fuzz::Input& input);                      \
  extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) { \
    ::parmg::fuzz::RunOrAbort(&ParmgFuzzBody_##name, #name, data, size);              \
    return 0;                                                                         \
  }                                                                                   \
  static void ParmgFuzzBody_##name(::parmg::fuzz::Input& input)
#else
#define PARMG_FUZZ_TARGET(name)                                     \
  static void ParmgFuzzBody_##name(::parmg::fuzz::Input& input);    \
  [[maybe_unused]] static const bool parmg_fuzz_registered_##name = \
      ::parmg::fuzz::Register(#name, &ParmgFuzzBody_##name);        \
  static void ParmgFuzzBody_##name(::parmg::fuzz::Input& input)
#endif
