// SPDX-License-Identifier: BSD-3-Clause
// A dataroot made from another one (`parmg fuse`, `parmg fog`): every file of the input shared
// into the output except the ones the command rewrites, written under a staging name and moved
// into place whole (StagedFolder), so a reader sees the old output or the new one, never a mix.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>

namespace parmg {

/// Refuses (InputError naming --out) an output folder that is the input, lies inside it or holds
/// it, or that exists, is not empty and is not a previous output of the same command: one that
/// holds 'marker' (a path relative to it, e.g. "parmg_fusion/fusion.json"), which a rerun replaces.
void CheckDerivedRoot(const std::filesystem::path& input, const std::filesystem::path& out, const std::string& marker);

/// What MirrorDataroot did.
struct MirrorStats {
  std::size_t linked = 0;    ///< hard links
  std::size_t copied = 0;    ///< copies, where a hard link was refused (another file system, ...)
  std::size_t symlinks = 0;  ///< symbolic links, recreated to point where the input's point
  std::size_t skipped = 0;   ///< files 'skip' kept out
};

/// Shares every file under 'input' into 'out' at the same relative path: a hard link where the file
/// system allows it, else a copy; a symbolic link to a file becomes one to the same (absolute)
/// target, a linked folder a folder of its own (what it holds is shared file by file). Files
/// for which 'skip' (given the path relative to 'input') says yes are left out: the caller writes
/// them. Folders are made as needed. InputError naming the file for one that cannot be shared.
MirrorStats MirrorDataroot(const std::filesystem::path& input, const std::filesystem::path& out,
                           const std::function<bool(const std::filesystem::path& relative)>& skip);

}  // namespace parmg
