// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/io/derived_root.hpp"

#include "parmg/core/error.hpp"

namespace parmg {
namespace {

namespace fs = std::filesystem;

// Whether 'inner' is 'outer' or lies inside it (both weakly canonical).
bool Within(const fs::path& inner, const fs::path& outer) {
  auto i = inner.begin();
  for (auto o = outer.begin(); o != outer.end(); ++o, ++i) {
    if (o->empty()) continue;  // a trailing separator
    if (i == inner.end() || *i != *o) return false;
  }
  return true;
}

}  // namespace

void CheckDerivedRoot(const fs::path& input, const fs::path& out, const std::string& marker) {
  std::error_code ec;
  const fs::path in = fs::weakly_canonical(input, ec);
  if (ec || !fs::is_directory(in, ec)) throw InputError(input.string() + ": no such dataroot");
  const fs::path o = fs::weakly_canonical(out, ec);
  if (ec) throw InputError("--out " + out.string() + ": cannot resolve: " + ec.message());
  if (Within(o, in)) {
    throw InputError("--out " + out.string() + ": lies inside the input " + input.string() +
                     " (the output would become part of what it is made from)");
  }
  if (Within(in, o)) {
    throw InputError("--out " + out.string() + ": holds the input " + input.string() +
                     " (replacing it would delete the input)");
  }
  if (!fs::exists(o, ec)) return;
  if (!fs::is_directory(o, ec)) throw InputError("--out " + out.string() + ": exists and is not a folder");
  if (fs::is_empty(o, ec) || fs::exists(o / marker, ec)) return;
  throw InputError("--out " + out.string() + ": exists, is not empty and is not an output of this command (no " +
                   marker + "); choose another folder or remove it");
}

MirrorStats MirrorDataroot(const fs::path& input, const fs::path& out,
                           const std::function<bool(const fs::path& relative)>& skip) {
  MirrorStats stats;
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw InputError(out.string() + ": cannot create: " + ec.message());
  // Into linked folders too: a file to rewrite may lie in one.
  fs::recursive_directory_iterator it(input, fs::directory_options::follow_directory_symlink, ec);
  if (ec) throw InputError(input.string() + ": cannot list: " + ec.message());
  for (const fs::recursive_directory_iterator end; it != end; it.increment(ec)) {
    if (ec) throw InputError(input.string() + ": cannot list: " + ec.message());
    const fs::path& from = it->path();
    const fs::path relative = from.lexically_relative(input);
    const fs::path to = out / relative;
    const fs::file_status status = it->symlink_status(ec);
    if (fs::is_directory(status) || (fs::is_symlink(status) && fs::is_directory(it->status(ec)))) {
      fs::create_directories(to, ec);
      if (ec) throw InputError(to.string() + ": cannot create: " + ec.message());
      continue;
    }
    if (skip && skip(relative)) {
      ++stats.skipped;
      continue;
    }
    if (fs::is_symlink(status)) {
      const fs::path target = fs::canonical(from, ec);
      if (ec) throw InputError(from.string() + ": a link to nothing: " + ec.message());
      fs::create_symlink(target, to, ec);
      if (ec) throw InputError(to.string() + ": cannot link to " + target.string() + ": " + ec.message());
      ++stats.symlinks;
      continue;
    }
    fs::create_hard_link(from, to, ec);
    if (!ec) {
      ++stats.linked;
      continue;
    }
    fs::copy_file(from, to, fs::copy_options::overwrite_existing, ec);
    if (ec) throw InputError(to.string() + ": cannot copy " + from.string() + ": " + ec.message());
    ++stats.copied;
  }
  return stats;
}

}  // namespace parmg
