// SPDX-License-Identifier: BSD-3-Clause
#include "fuzz_target.hpp"

#include <cxxabi.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <map>
#include <memory>
#include <system_error>
#include <typeinfo>

#include "parmg/core/error.hpp"

namespace parmg::fuzz {
namespace {

namespace fs = std::filesystem;

// The process's scratch folder; removed with everything in it when the process exits normally
// (a crash leaves it: tools/run-fuzzers gives each run a TMPDIR of its own and removes that).
class ProcessScratch {
 public:
  ProcessScratch() {
    fs::path base;
    std::error_code ec;
    if (const char* tmp = std::getenv("TMPDIR"); tmp != nullptr && *tmp != '\0') {
      base = tmp;
    } else if (fs::is_directory("/dev/shm", ec) && ::access("/dev/shm", W_OK) == 0) {
      base = "/dev/shm";  // memory: a write per execution costs no disk
    } else {
      base = fs::temp_directory_path();
    }
    root_ = base / ("parmg-fuzz-" + std::to_string(::getpid()));
    fs::remove_all(root_, ec);
    fs::create_directories(root_);
  }
  ~ProcessScratch() {
    std::error_code ignored;
    fs::remove_all(root_, ignored);
  }
  ProcessScratch(const ProcessScratch&) = delete;
  ProcessScratch& operator=(const ProcessScratch&) = delete;

  const fs::path& For(const std::string& name) {
    auto it = dirs_.find(name);
    if (it == dirs_.end()) {
      it = dirs_.emplace(name, root_ / name).first;
      fs::create_directories(it->second);
    }
    return it->second;
  }

 private:
  fs::path root_;
  std::map<std::string, fs::path> dirs_;
};

// What Require throws: no std::exception a reader could throw itself.
struct BrokenPromise {
  const char* what;
};

// The dynamic type of an exception, readable.
std::string TypeName(const std::type_info& type) {
  int status = 0;
  const std::unique_ptr<char, void (*)(void*)> name(abi::__cxa_demangle(type.name(), nullptr, nullptr, &status),
                                                    std::free);
  return status == 0 && name ? name.get() : type.name();
}

// An InputError's message as the oracle wants it: one line, starting with one of 'prefixes'.
Outcome JudgeInputError(const std::string& message, const std::vector<std::string>& prefixes) {
  if (message.empty()) return {Outcome::Kind::kBug, "an InputError with an empty message"};
  if (message.find_first_of("\r\n") != std::string::npos) {
    return {Outcome::Kind::kBug, "an InputError of more than one line: " + parmg::error_detail::OneLine(message)};
  }
  bool named = prefixes.empty();
  for (const std::string& p : prefixes) named = named || message.compare(0, p.size(), p) == 0;
  if (!named) {
    std::string expected;
    for (const std::string& p : prefixes) expected += (expected.empty() ? "'" : " or '") + p + "'";
    return {Outcome::Kind::kBug,
            "an InputError that does not start with " + expected + ": " + parmg::error_detail::OneLine(message)};
  }
  return {Outcome::Kind::kInputError, message};
}

}  // namespace

std::uint8_t Input::TakeByte() {
  if (taken_ >= bytes_.size()) return 0;
  return static_cast<std::uint8_t>(bytes_[taken_++]);
}

const fs::path& ScratchDir(const std::string& name) {
  static ProcessScratch scratch;
  return scratch.For(name);
}

void WriteFile(const fs::path& path, std::string_view bytes) {
  if (path.has_parent_path()) fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) {
    std::fprintf(stderr, "parmg fuzz: cannot write the scratch file %s\n", path.c_str());
    std::abort();
  }
}

void Require(bool condition, const char* what) {
  if (!condition) throw BrokenPromise{what};
}

Skeleton::Skeleton(fs::path root, std::vector<std::pair<std::string, std::string>> files)
    : root_(std::move(root)), files_(std::move(files)) {
  for (const auto& [name, content] : files_) WriteFile(root_ / name, content);
}

Skeleton::Replaced::Replaced(const Skeleton& skeleton, std::size_t i, std::string_view bytes)
    : skeleton_(skeleton), i_(i) {
  WriteFile(skeleton_.root_ / skeleton_.files_[i_].first, bytes);
}

Skeleton::Replaced::~Replaced() {
  WriteFile(skeleton_.root_ / skeleton_.files_[i_].first, skeleton_.files_[i_].second);
}

Outcome Run(TargetBody body, const std::uint8_t* data, std::size_t size) {
  Input input(data, size);
  try {
    body(input);
    return {};
  } catch (const InputError& e) {
    return JudgeInputError(e.what(), input.error_prefixes());
  } catch (const BrokenPromise& e) {
    return {Outcome::Kind::kBug, std::string("the reader accepted the input but broke a promise: ") + e.what};
  } catch (const std::exception& e) {
    return {Outcome::Kind::kBug, "an exception other than InputError escaped: " + TypeName(typeid(e)) + ": " +
                                     parmg::error_detail::OneLine(e.what())};
  } catch (...) {
    return {Outcome::Kind::kBug, "an exception that is no std::exception escaped"};
  }
}

void RunOrAbort(TargetBody body, const char* target, const std::uint8_t* data, std::size_t size) {
  const Outcome outcome = Run(body, data, size);
  if (outcome.kind != Outcome::Kind::kBug) return;
  std::fprintf(stderr, "\nparmg fuzz %s: BUG: %s\n", target, outcome.message.c_str());
  std::fflush(stderr);
  std::abort();
}

std::vector<std::pair<std::string, TargetBody>>& Targets() {
  static std::vector<std::pair<std::string, TargetBody>> targets;
  return targets;
}

bool Register(const char* name, TargetBody body) {
  Targets().emplace_back(name, body);
  return true;
}

}  // namespace parmg::fuzz
