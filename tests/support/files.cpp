// SPDX-License-Identifier: BSD-3-Clause
#include "files.hpp"

#include <fstream>
#include <iterator>

namespace parmg::test {

std::string Slurp(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace parmg::test
