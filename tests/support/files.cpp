// SPDX-License-Identifier: BSD-3-Clause
#include "files.hpp"

#include <fstream>
#include <iterator>
#include <sstream>

namespace parmg::test {

std::string Slurp(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

CsvRows ReadCsv(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  std::stringstream hs(line);
  for (std::string f; std::getline(hs, f, ',');) header.push_back(f);
  CsvRows rows;
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    std::map<std::string, std::string> row;
    std::size_t i = 0;
    for (std::string f; std::getline(ls, f, ',');) row[header.at(i++)] = f;
    rows.push_back(row);
  }
  return rows;
}

}  // namespace parmg::test
