// SPDX-License-Identifier: BSD-3-Clause
// docs/config.md lists the keys as the tables declare them: its key tables are these tests'
// rendering of ConfigKeys() and MountKeys(), so a key added, renamed or re-defaulted in the code
// fails here until the docs say so (the failure prints the table to paste).
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iterator>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "parmg/io/config_file.hpp"

namespace parmg {
namespace {

namespace fs = std::filesystem;

const fs::path kDoc = fs::path(PARMG_FIXTURES_DIR) / "../../docs/config.md";

// A default as the docs show it: JSON, floats at 7 digits (a float's 1e-3 is 0.001 there, not
// the 0.0010000000474974513 summary.json prints for the same value).
std::string Shown(const nlohmann::ordered_json& v) {
  if (!v.is_number_float()) return v.dump();
  std::ostringstream out;
  out << std::setprecision(7) << v.get<double>();
  return out.str();
}

template <typename Key>
std::string Table(const std::vector<Key>& keys, const std::string& prefix) {
  std::string out = "| key | type | default | unit | what | must be |\n|---|---|---|---|---|---|\n";
  for (const Key& k : keys) {
    out += "| `" + prefix + k.path + "` | " + k.type + " | `" + Shown(k.default_value) + "` | " + k.unit + " | " +
           k.doc + " | " + k.check + " |\n";
  }
  return out;
}

// The text between "<!-- NAME -->" and "<!-- /NAME -->".
std::string Section(const std::string& doc, const std::string& name) {
  const std::string open = "<!-- " + name + " -->\n", close = "<!-- /" + name + " -->";
  const std::size_t a = doc.find(open), b = doc.find(close);
  if (a == std::string::npos || b == std::string::npos || b < a) return "(no section " + name + ")";
  return doc.substr(a + open.size(), b - a - open.size());
}

TEST(ConfigDocs, TheKeyTablesAreTheCodes) {
  std::ifstream in(kDoc);
  ASSERT_TRUE(in) << kDoc;
  const std::string doc{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  EXPECT_EQ(Section(doc, "config-keys"), Table(ConfigKeys(), "")) << "docs/config.md, the host's keys";
  EXPECT_EQ(Section(doc, "mount-keys"), Table(MountKeys(), "sensors[i].")) << "docs/config.md, a sensors: item";
}

}  // namespace
}  // namespace parmg
