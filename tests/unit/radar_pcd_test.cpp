// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/io/radar_pcd.hpp"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>

#include "files.hpp"
#include "parmg/core/error.hpp"
#include "parmg/core/radar_filter.hpp"
#include "temp_dir.hpp"

namespace parmg {
namespace {

namespace fs = std::filesystem;

const fs::path kFixtures = fs::path(PARMG_FIXTURES_DIR) / "nuscenes_radar";
const fs::path kBackLeft =
    kFixtures / "RADAR_BACK_LEFT/n015-2018-07-25-16-15-50+0800__RADAR_BACK_LEFT__1532506682462345.pcd";
const fs::path kBackRight =
    kFixtures / "RADAR_BACK_RIGHT/n008-2018-08-01-15-34-25-0400__RADAR_BACK_RIGHT__1533152711219287.pcd";
const fs::path kFront = kFixtures / "RADAR_FRONT/n008-2018-05-21-11-06-59-0400__RADAR_FRONT__1526915243042374.pcd";

using test::Slurp;

class RadarPcdFiles : public ::testing::Test {
 protected:
  fs::path Write(const std::string& name, const std::string& bytes) const {
    const fs::path path = dir_ / name;
    std::ofstream(path, std::ios::binary) << bytes;
    return path;
  }

  // The front sweep split at the end of its DATA line.
  static std::pair<std::string, std::string> FrontHeaderAndBody() {
    const std::string all = Slurp(kFront);
    const std::size_t end = all.find("DATA binary\n") + std::string("DATA binary\n").size();
    return {all.substr(0, end), all.substr(end)};
  }

  static std::string Replace(std::string s, const std::string& from, const std::string& to) {
    const std::size_t at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) s.replace(at, from.size(), to);
    return s;
  }

  // Expects ReadRadarPcd to throw an InputError naming the file and containing 'phrase'.
  static void ExpectError(const fs::path& path, const std::string& phrase) {
    try {
      const RadarPcd pcd = ReadRadarPcd(path);
      ADD_FAILURE() << path << ": read " << pcd.detections.size() << " points, expected an error with '" << phrase
                    << "'";
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind(path.string() + ": ", 0), 0U) << what;
      EXPECT_NE(what.find(phrase), std::string::npos) << what;
      EXPECT_EQ(what.find('\n'), std::string::npos) << "one line: " << what;
    }
  }

  const test::TempDir tmp_{"pcd"};
  const fs::path dir_ = tmp_.path();
};

TEST(RadarPcdReal, HeaderFacts) {
  for (const fs::path& path : {kBackLeft, kBackRight, kFront}) {
    const RadarPcd pcd = ReadRadarPcd(path);
    EXPECT_EQ(pcd.header.version, "0.7");
    EXPECT_EQ(pcd.header.data, "binary");
    EXPECT_EQ(pcd.header.width, 125U);
    EXPECT_EQ(pcd.header.height, 1U);
    EXPECT_EQ(pcd.header.points, 125U);
    EXPECT_EQ(pcd.header.header_bytes, 370U);
    EXPECT_EQ(pcd.header.point_step_bytes, 43U);
    ASSERT_EQ(pcd.header.fields.size(), 18U);
    for (std::size_t i = 0; i < 18; ++i) EXPECT_EQ(pcd.header.fields[i].name, NuScenesRadarFieldNames()[i]);
    EXPECT_EQ(pcd.header.fields[4].name, "id");
    EXPECT_EQ(pcd.header.fields[4].size_bytes, 2);
    EXPECT_EQ(pcd.header.fields[4].type, 'I');
    EXPECT_EQ(pcd.header.fields[5].type, 'F');
    EXPECT_EQ(pcd.detections.size(), 125U);
    EXPECT_FALSE(pcd.empty_by_nan_marker);
  }
}

TEST(RadarPcdReal, ZeroPaddingAfterTheData) {
  for (const fs::path& path : {kBackLeft, kBackRight, kFront}) {
    const RadarPcd pcd = ReadRadarPcd(path);
    EXPECT_EQ(pcd.file_bytes, 4096U + 43U * 125U);             // 9471
    EXPECT_EQ(pcd.trailing_bytes, 9471U - 370U - 43U * 125U);  // 3726
    EXPECT_TRUE(pcd.trailing_bytes_all_zero);
    // Independently of the reader: every byte after the point block is zero.
    const std::string bytes = Slurp(path);
    ASSERT_EQ(bytes.size(), 9471U);
    EXPECT_EQ(bytes.find_first_not_of('\0', 370 + 43 * 125), std::string::npos);
  }
}

TEST(RadarPcdReal, ChosenPointsHaveTheirExactValues) {
  // Values read independently with numpy (structured dtype over the 43-byte records).
  const RadarPcd front = ReadRadarPcd(kFront);
  const RadarDetection& f0 = front.detections[0];
  EXPECT_EQ(f0.x_m, 2.2F);
  EXPECT_EQ(f0.y_m, -2.5F);
  EXPECT_EQ(f0.z_m, 0.0F);
  EXPECT_EQ(f0.dyn_prop, 3);
  EXPECT_EQ(f0.id, 0);
  EXPECT_EQ(f0.rcs_dbsm, -4.5F);
  EXPECT_EQ(f0.vx_mps, 0.0F);
  EXPECT_EQ(f0.vx_comp_mps, 0.0016725226305425167F);
  EXPECT_EQ(f0.vy_comp_mps, -0.0019005938665941358F);
  EXPECT_EQ(f0.is_quality_valid, 1);
  EXPECT_EQ(f0.ambig_state, 3);
  EXPECT_EQ(f0.x_rms, 19);
  EXPECT_EQ(f0.y_rms, 19);
  EXPECT_EQ(f0.invalid_state, 10);
  EXPECT_EQ(f0.pdh0, 3);
  EXPECT_EQ(f0.vx_rms, 18);
  EXPECT_EQ(f0.vy_rms, 3);
  const RadarDetection& f124 = front.detections[124];
  EXPECT_EQ(f124.x_m, 220.2F);
  EXPECT_EQ(f124.y_m, 31.5F);
  EXPECT_EQ(f124.id, 124);
  EXPECT_EQ(f124.rcs_dbsm, 10.5F);
  EXPECT_EQ(f124.invalid_state, 16);
  EXPECT_EQ(f124.y_rms, 25);

  const RadarPcd left = ReadRadarPcd(kBackLeft);
  const RadarDetection& l62 = left.detections[62];
  EXPECT_EQ(l62.x_m, 43.8F);
  EXPECT_EQ(l62.y_m, 3.5F);
  EXPECT_EQ(l62.dyn_prop, 1);
  EXPECT_EQ(l62.id, 62);
  EXPECT_EQ(l62.rcs_dbsm, 5.5F);
  EXPECT_EQ(l62.vx_mps, 7.25F);
  EXPECT_EQ(l62.vy_mps, -0.75F);
  EXPECT_EQ(l62.vx_comp_mps, 0.02857011929154396F);
  EXPECT_EQ(l62.vy_comp_mps, 0.002283000387251377F);

  const RadarPcd right = ReadRadarPcd(kBackRight);
  const RadarDetection& r124 = right.detections[124];
  EXPECT_EQ(r124.x_m, 212.0F);
  EXPECT_EQ(r124.y_m, -29.5F);
  EXPECT_EQ(r124.rcs_dbsm, 24.0F);
  EXPECT_EQ(r124.vx_mps, 8.75F);
  EXPECT_EQ(r124.vy_mps, -6.75F);
  EXPECT_EQ(r124.y_rms, 26);
  // ids run 0..124 in file order in all three sweeps.
  for (const RadarPcd* pcd : {&front, &left, &right}) {
    for (std::size_t i = 0; i < pcd->detections.size(); ++i) EXPECT_EQ(pcd->detections[i].id, static_cast<int>(i));
  }
}

TEST(RadarPcdReal, KeptCountsUnderTheDefaultFilters) {
  const RadarFilter filter{RadarFilterConfig{}};
  const std::array<std::pair<fs::path, std::array<std::size_t, 2>>, 3> expected = {{
      {kBackLeft, {70, 42}},
      {kBackRight, {69, 25}},
      {kFront, {56, 18}},
  }};
  for (const auto& [path, counts] : expected) {
    const RadarPcd pcd = ReadRadarPcd(path);
    std::size_t quality = 0;
    for (const RadarDetection& d : pcd.detections) quality += filter.ClassifyQuality(d) == RadarRejectReason::kKept;
    EXPECT_EQ(quality, counts[0]) << path;
    std::vector<RadarDetection> kept;
    EXPECT_EQ(filter.Apply(pcd.detections, kept).kept, counts[1]) << path;
  }
  RadarFilterConfig off;
  off.quality_filters_enabled = false;
  off.max_range_m = 1e6;
  std::vector<RadarDetection> kept;
  EXPECT_EQ(RadarFilter(off).Apply(ReadRadarPcd(kFront).detections, kept).kept, 125U);
}

TEST(RadarPcdNames, ParsesNuScenesFileNames) {
  const auto name = ParseNuScenesFileName(kBackLeft.filename().string());
  ASSERT_TRUE(name.has_value());
  EXPECT_EQ(name->log, "n015-2018-07-25-16-15-50+0800");
  EXPECT_EQ(name->channel, "RADAR_BACK_LEFT");
  EXPECT_EQ(name->stamp_us, 1532506682462345);
  const auto lidar = ParseNuScenesFileName("n008-2018-08-01-15-16-36-0400__LIDAR_TOP__1533151603547590.pcd.bin");
  ASSERT_TRUE(lidar.has_value());
  EXPECT_EQ(lidar->channel, "LIDAR_TOP");
  EXPECT_FALSE(ParseNuScenesFileName("scan.pcd").has_value());
  EXPECT_FALSE(ParseNuScenesFileName("a__B__12x.pcd").has_value());
  EXPECT_FALSE(ParseNuScenesFileName("a____12.pcd").has_value());
}

TEST_F(RadarPcdFiles, AsciiAndBinaryCompressedReadTheSameValues) {
  // Both variants written by PCL's own writer from the real binary file.
  pcl::PCDReader reader;
  pcl::PCLPointCloud2 cloud;
  ASSERT_EQ(reader.read(kFront.string(), cloud), 0);
  const fs::path ascii = dir_ / "front_ascii.pcd";
  const fs::path compressed = dir_ / "front_compressed.pcd";
  pcl::PCDWriter writer;
  ASSERT_EQ(writer.writeASCII(ascii.string(), cloud, Eigen::Vector4f::Zero(), Eigen::Quaternionf::Identity(), 9), 0);
  ASSERT_EQ(writer.writeBinaryCompressed(compressed.string(), cloud), 0);

  const RadarPcd binary = ReadRadarPcd(kFront);
  for (const fs::path& path : {ascii, compressed}) {
    const RadarPcd other = ReadRadarPcd(path);
    EXPECT_EQ(other.header.data, path == ascii ? "ascii" : "binary_compressed");
    ASSERT_EQ(other.detections.size(), 125U) << path;
    for (std::size_t i = 0; i < 125; ++i) {
      const RadarDetection& a = binary.detections[i];
      const RadarDetection& b = other.detections[i];
      EXPECT_EQ(a.x_m, b.x_m);
      EXPECT_EQ(a.y_m, b.y_m);
      EXPECT_EQ(a.rcs_dbsm, b.rcs_dbsm);
      EXPECT_EQ(a.vx_comp_mps, b.vx_comp_mps);
      EXPECT_EQ(a.vy_comp_mps, b.vy_comp_mps);
      EXPECT_EQ(a.id, b.id);
      EXPECT_EQ(a.dyn_prop, b.dyn_prop);
      EXPECT_EQ(a.invalid_state, b.invalid_state);
      EXPECT_EQ(a.ambig_state, b.ambig_state);
      EXPECT_EQ(a.vy_rms, b.vy_rms);
    }
  }
}

TEST_F(RadarPcdFiles, NanFirstPointIsAnEmptyCloud) {
  auto [header, body] = FrontHeaderAndBody();
  const float nan = std::nanf("");
  std::memcpy(body.data(), &nan, sizeof nan);
  const RadarPcd pcd = ReadRadarPcd(Write("nan.pcd", header + body));
  EXPECT_TRUE(pcd.empty_by_nan_marker);
  EXPECT_TRUE(pcd.detections.empty());
  EXPECT_EQ(pcd.header.points, 125U);
}

TEST_F(RadarPcdFiles, ZeroPointsIsAnEmptyCloud) {
  auto [header, body] = FrontHeaderAndBody();
  header = Replace(Replace(header, "WIDTH 125", "WIDTH 0"), "POINTS 125", "POINTS 0");
  const RadarPcd pcd = ReadRadarPcd(Write("zero.pcd", header));
  EXPECT_TRUE(pcd.detections.empty());
  EXPECT_FALSE(pcd.empty_by_nan_marker);
}

TEST_F(RadarPcdFiles, MissingFileAndDirectory) {
  ExpectError(dir_ / "nope.pcd", "no such file");
  fs::create_directories(dir_ / "folder.pcd");
  ExpectError(dir_ / "folder.pcd", "is a directory");
}

TEST_F(RadarPcdFiles, EmptyGarbageAndTruncatedHeader) {
  ExpectError(Write("empty.pcd", ""), "is empty");
  ExpectError(Write("garbage.pcd", std::string("\x89PNG\r\n\x1a\n", 8) + std::string(64, '\0')), "not text");
  const std::string all = Slurp(kFront);
  ExpectError(Write("cut150.pcd", all.substr(0, 150)), "header ends before its DATA line");
  ExpectError(Write("cut360.pcd", all.substr(0, 360)), "header ends before its DATA line");
  ExpectError(Write("words.pcd", "hello world\n"), "unknown key 'hello'");
  ExpectError(Write("long.pcd", std::string(70000, 'a')), "no DATA line in the first 65536 bytes");
}

TEST_F(RadarPcdFiles, TruncatedBody) {
  const auto [header, body] = FrontHeaderAndBody();
  ExpectError(Write("body1000.pcd", header + body.substr(0, 1000)), "needs 5375 data bytes");
  ExpectError(Write("nobody.pcd", header), "truncated file");
}

TEST_F(RadarPcdFiles, HeaderListsThatDisagree) {
  const auto [header, body] = FrontHeaderAndBody();
  ExpectError(Write("size.pcd", Replace(header, "SIZE 4 4 4 1 2", "SIZE 4 4 1 2") + body),
              "SIZE has 17 entries but FIELDS has 18");
  ExpectError(Write("type.pcd", Replace(header, "TYPE F F F I I", "TYPE F F I I") + body),
              "TYPE has 17 entries but FIELDS has 18");
  ExpectError(Write("count.pcd", Replace(header, "COUNT 1 1 1 1 1", "COUNT 1 1 1 1") + body),
              "COUNT has 17 entries but FIELDS has 18");
  ExpectError(Write("badtype.pcd", Replace(header, "TYPE F F F I I", "TYPE F F F X I") + body),
              "TYPE of field 'dyn_prop' is 'X'");
  ExpectError(Write("badsize.pcd", Replace(header, "SIZE 4 4 4 1 2", "SIZE 4 4 4 1 3") + body),
              "field 'id' has TYPE I with SIZE 3");
  ExpectError(Write("nosize.pcd", Replace(header, "SIZE 4 4 4 1 2 4 4 4 4 4 1 1 1 1 1 1 1 1\n", "") + body),
              "no SIZE line");
  ExpectError(Write("wh.pcd", Replace(header, "POINTS 125", "POINTS 124") + body),
              "WIDTH 125 x HEIGHT 1 = 125 disagrees with POINTS 124");
  ExpectError(Write("data.pcd", Replace(header, "DATA binary", "DATA binary_lzf") + body), "DATA is 'binary_lzf'");
  ExpectError(Write("num.pcd", Replace(header, "WIDTH 125", "WIDTH 12x") + body), "WIDTH: '12x' is not a valid number");
}

TEST_F(RadarPcdFiles, RequiredFieldsAndCounts) {
  const auto [header, body] = FrontHeaderAndBody();
  ExpectError(Write("nopdh0.pcd", Replace(header, " pdh0 ", " pdhX ") + body), "lacks the required radar field 'pdh0'");
  ExpectError(Write("lacks.pcd", Replace(header, " vx_rms ", " vy_rms ") + body),
              "lacks the required radar field 'vx_rms'");
  ExpectError(Write("twice.pcd", Replace(header, "FIELDS x y z ", "FIELDS x y x ") + body),
              "lists the radar field 'x' twice");
  // COUNT 2 on the last field keeps the sizes consistent only if the data grows: the field check comes first.
  ExpectError(Write("count2.pcd", Replace(header, "COUNT 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1",
                                          "COUNT 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 2") +
                                      body),
              "radar field 'vy_rms' has COUNT 2, expected 1");
}

TEST_F(RadarPcdFiles, PointsLargerOrSmallerThanTheData) {
  const auto [header, body] = FrontHeaderAndBody();
  const std::string more = Replace(Replace(header, "WIDTH 125", "WIDTH 200"), "POINTS 125", "POINTS 200");
  // With the nuScenes zero padding the 200 records fit in the file: the layout check catches it.
  ExpectError(Write("more_padded.pcd", more + body), "POINTS 200 disagrees with the data");
  // Without padding the data block is simply too short.
  ExpectError(Write("more_unpadded.pcd", more + body.substr(0, 43 * 125)), "POINTS 200 needs 8600 data bytes");
  const std::string fewer = Replace(Replace(header, "WIDTH 125", "WIDTH 100"), "POINTS 125", "POINTS 100");
  ExpectError(Write("fewer_padded.pcd", fewer + body), "POINTS 100 disagrees with the data");
  ExpectError(Write("fewer_unpadded.pcd", fewer + body.substr(0, 43 * 125)), "not zero padding");
  ExpectError(
      Write("huge.pcd",
            Replace(Replace(header, "WIDTH 125", "WIDTH 99999999999"), "POINTS 125", "POINTS 99999999999") + body),
      "POINTS 99999999999 is larger than the whole file");
}

TEST_F(RadarPcdFiles, UnpaddedBinaryIsFine) {
  const auto [header, body] = FrontHeaderAndBody();
  const RadarPcd pcd = ReadRadarPcd(Write("unpadded.pcd", header + body.substr(0, 43 * 125)));
  EXPECT_EQ(pcd.detections.size(), 125U);
  EXPECT_EQ(pcd.trailing_bytes, 0U);
  EXPECT_EQ(pcd.detections[124].x_m, 220.2F);
}

TEST_F(RadarPcdFiles, CorruptAsciiAndCompressedBlocks) {
  pcl::PCDReader reader;
  pcl::PCLPointCloud2 cloud;
  ASSERT_EQ(reader.read(kFront.string(), cloud), 0);
  pcl::PCDWriter writer;
  const fs::path ascii = dir_ / "a.pcd";
  const fs::path compressed = dir_ / "c.pcd";
  ASSERT_EQ(writer.writeASCII(ascii.string(), cloud, Eigen::Vector4f::Zero(), Eigen::Quaternionf::Identity(), 9), 0);
  ASSERT_EQ(writer.writeBinaryCompressed(compressed.string(), cloud), 0);

  const std::string a = Slurp(ascii);
  const std::size_t half = a.find('\n', a.find("DATA ascii\n") + 2000);
  ExpectError(Write("a_short.pcd", a.substr(0, half + 1)), "but POINTS says 125 (truncated file?)");
  std::string bad_token = a;
  bad_token.insert(a.find('\n', a.find("DATA ascii\n")) + 1, "abc");
  ExpectError(Write("a_token.pcd", bad_token), "ascii point 0 holds 'abc2.20000005'");
  std::string short_line = a;
  const std::size_t line2 = a.find('\n', a.find("DATA ascii\n")) + 1;
  short_line.erase(a.rfind(' ', a.find('\n', line2)), a.find('\n', line2) - a.rfind(' ', a.find('\n', line2)));
  ExpectError(Write("a_values.pcd", short_line), "ascii point 0 has 17 values, expected 18");

  const std::string c = Slurp(compressed);
  const std::size_t data = c.find("DATA binary_compressed\n") + std::string("DATA binary_compressed\n").size();
  ExpectError(Write("c_short.pcd", c.substr(0, data + 100)), "only 92 follow (truncated file)");
  ExpectError(Write("c_sizes.pcd", c.substr(0, data + 4)), "ends before its two block sizes");
  std::string bad_sizes = c;
  const std::uint32_t huge = 0x7fffffff;
  std::memcpy(bad_sizes.data() + data + 4, &huge, sizeof huge);  // uncompressed size
  ExpectError(Write("c_huge.pcd", bad_sizes), "unpacks to 2147483647 bytes but POINTS 125 x 43 bytes needs 5375");
  std::string bad_lzf = c;
  for (std::size_t i = data + 8; i < data + 40; ++i) bad_lzf[i] = static_cast<char>(0xff);  // corrupt LZF stream
  ExpectError(Write("c_lzf.pcd", bad_lzf), "could not be decoded");
}

}  // namespace
}  // namespace parmg

namespace parmg {
namespace {

TEST_F(RadarPcdFiles, WriterReproducesTheRealFilesByteForByte) {
  // Read each real sweep and write its detections: the same bytes (header, packed records, padding).
  for (const char* channel : {"RADAR_FRONT", "RADAR_BACK_LEFT", "RADAR_BACK_RIGHT"}) {
    for (const auto& e : fs::directory_iterator(fs::path(PARMG_FIXTURES_DIR) / "nuscenes_radar" / channel)) {
      const RadarPcd real = ReadRadarPcd(e.path());
      const fs::path copy = dir_ / e.path().filename();
      WriteRadarPcd(copy, real.detections);
      EXPECT_TRUE(Slurp(copy) == Slurp(e.path())) << channel;
    }
  }
}

TEST_F(RadarPcdFiles, WriterMarksAnEmptyCycleTheDevkitWay) {
  WriteRadarPcd(dir_ / "empty.pcd", {});
  const RadarPcd back = ReadRadarPcd(dir_ / "empty.pcd");
  EXPECT_TRUE(back.empty_by_nan_marker);
  EXPECT_TRUE(back.detections.empty());
  EXPECT_EQ(back.header.points, 1U);
  EXPECT_EQ(back.file_bytes, 4096U + 43U);
  EXPECT_THROW(WriteRadarPcd(dir_ / "no" / "such" / "folder.pcd", {}), InputError);
}

}  // namespace
}  // namespace parmg

// The decoder choice: DATA binary with exactly the nuScenes record is decoded from the reader's
// field table; any other record, ascii and binary_compressed by PCL. These tests spell the record
// out themselves, independently of that table.
namespace parmg {
namespace {

struct HandField {
  std::string name;
  int size;
  char type;
};

// The nuScenes radar record as the real files declare it (43 packed bytes).
std::vector<HandField> NuScenesLayout() {
  return {{"x", 4, 'F'},
          {"y", 4, 'F'},
          {"z", 4, 'F'},
          {"dyn_prop", 1, 'I'},
          {"id", 2, 'I'},
          {"rcs", 4, 'F'},
          {"vx", 4, 'F'},
          {"vy", 4, 'F'},
          {"vx_comp", 4, 'F'},
          {"vy_comp", 4, 'F'},
          {"is_quality_valid", 1, 'I'},
          {"ambig_state", 1, 'I'},
          {"x_rms", 1, 'I'},
          {"y_rms", 1, 'I'},
          {"invalid_state", 1, 'I'},
          {"pdh0", 1, 'I'},
          {"vx_rms", 1, 'I'},
          {"vy_rms", 1, 'I'}};
}

using HandPoint = std::vector<double>;  // one value per field of the layout, in its order

std::string HandHeader(const std::vector<HandField>& layout, std::size_t points) {
  std::string fields, sizes, types, counts;
  for (const HandField& f : layout) {
    fields += " " + f.name;
    sizes += " " + std::to_string(f.size);
    types += std::string(" ") + f.type;
    counts += " 1";
  }
  return fmt::format(
      "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS{}\nSIZE{}\nTYPE{}\nCOUNT{}\nWIDTH {}\n"
      "HEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {}\nDATA binary\n",
      fields, sizes, types, counts, points, points);
}

template <typename T>
void Append(std::string& out, double v) {
  const auto value = static_cast<T>(v);
  out.append(reinterpret_cast<const char*>(&value), sizeof value);
}

std::string Pack(const std::vector<HandField>& layout, const std::vector<HandPoint>& points) {
  std::string out;
  for (const HandPoint& p : points) {
    for (std::size_t k = 0; k < layout.size(); ++k) {
      const HandField& f = layout[k];
      if (f.type == 'F') f.size == 4 ? Append<float>(out, p[k]) : Append<double>(out, p[k]);
      if (f.type == 'I')
        f.size == 1   ? Append<std::int8_t>(out, p[k])
        : f.size == 2 ? Append<std::int16_t>(out, p[k])
                      : Append<std::int32_t>(out, p[k]);
      if (f.type == 'U')
        f.size == 1   ? Append<std::uint8_t>(out, p[k])
        : f.size == 2 ? Append<std::uint16_t>(out, p[k])
                      : Append<std::uint32_t>(out, p[k]);
    }
  }
  return out;
}

template <typename T>
double Take(const char*& p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  p += sizeof v;
  return static_cast<double>(v);
}

// The values of nuScenes records, read with the hand-written layout.
std::vector<HandPoint> Unpack(const std::string& body, std::size_t points) {
  std::vector<HandPoint> out;
  const char* p = body.data();
  for (std::size_t i = 0; i < points; ++i) {
    HandPoint v;
    for (const HandField& f : NuScenesLayout()) {
      v.push_back(f.type == 'F' ? Take<float>(p) : f.size == 1 ? Take<std::int8_t>(p) : Take<std::int16_t>(p));
    }
    out.push_back(v);
  }
  return out;
}

HandPoint Values(const RadarDetection& d) {
  const auto v = [](auto value) { return static_cast<double>(value); };
  return {v(d.x_m),
          v(d.y_m),
          v(d.z_m),
          v(d.dyn_prop),
          v(d.id),
          v(d.rcs_dbsm),
          v(d.vx_mps),
          v(d.vy_mps),
          v(d.vx_comp_mps),
          v(d.vy_comp_mps),
          v(d.is_quality_valid),
          v(d.ambig_state),
          v(d.x_rms),
          v(d.y_rms),
          v(d.invalid_state),
          v(d.pdh0),
          v(d.vx_rms),
          v(d.vy_rms)};
}

// Equal values, with NaN equal to NaN and -0 different from +0.
void ExpectSameValues(const HandPoint& expected, const HandPoint& actual, const std::string& where) {
  ASSERT_EQ(expected.size(), actual.size()) << where;
  for (std::size_t k = 0; k < expected.size(); ++k) {
    const bool both_nan = std::isnan(expected[k]) && std::isnan(actual[k]);
    EXPECT_TRUE(both_nan || (expected[k] == actual[k] && std::signbit(expected[k]) == std::signbit(actual[k])))
        << where << ": field " << NuScenesLayout()[k].name << " is " << actual[k] << ", expected " << expected[k];
  }
}

// Two points that use every field's range: extremes of int8/int16, -0, a subnormal, infinity,
// and a NaN in the second point (only a NaN in the first one marks an empty cloud).
std::vector<HandPoint> EdgePoints() {
  const double inf = std::numeric_limits<double>::infinity();
  return {{1.5, -2.25, 0.125, -128, -32768, -7.5, 1e-40, -0.0, 123456.789, -1e30, 127, 4, -1, 31, 17, 7, 0, -100},
          {inf, std::nan(""), -inf, 127, 32767, 64.0, -3.0, 2.5, 0.0, 1e-3, -128, 3, 19, -19, 0, 1, 127, -128}};
}

TEST_F(RadarPcdFiles, HandMadeNuScenesRecordsAreDecodedDirectlyFieldByField) {
  const std::vector<HandPoint> points = EdgePoints();
  const std::string body = Pack(NuScenesLayout(), points);
  ASSERT_EQ(body.size(), 86U);
  const std::string header = HandHeader(NuScenesLayout(), 2);
  // Unpadded, and padded like the real files.
  for (const std::string& tail : {std::string(), std::string(4096 - header.size(), '\0')}) {
    const RadarPcd pcd = ReadRadarPcd(Write("hand.pcd", header + body + tail));
    EXPECT_EQ(pcd.decoder, PcdBodyDecoder::kNuScenesRecord);
    EXPECT_FALSE(pcd.empty_by_nan_marker);
    EXPECT_EQ(pcd.trailing_bytes, tail.size());
    ASSERT_EQ(pcd.detections.size(), 2U);
    for (std::size_t i = 0; i < 2; ++i) {
      HandPoint expected = points[i];
      for (std::size_t k = 0; k < expected.size(); ++k) {
        if (NuScenesLayout()[k].type == 'F') expected[k] = static_cast<float>(expected[k]);
      }
      ExpectSameValues(expected, Values(pcd.detections[i]), fmt::format("point {}", i));
    }
  }
  // The real sweeps take the direct path too.
  for (const fs::path& path : {kBackLeft, kBackRight, kFront}) {
    EXPECT_EQ(ReadRadarPcd(path).decoder, PcdBodyDecoder::kNuScenesRecord) << path;
  }
}

TEST_F(RadarPcdFiles, HandMadeTruncatedBodyIsAnError) {
  const std::string header = HandHeader(NuScenesLayout(), 2);
  const std::string body = Pack(NuScenesLayout(), EdgePoints());
  ExpectError(Write("cut85.pcd", header + body.substr(0, 85)), "POINTS 2 needs 86 data bytes after the");
  ExpectError(Write("cut20.pcd", header + body.substr(0, 20)), "but only 20 follow");
  ExpectError(Write("cut0.pcd", header), "but only 0 follow");
}

TEST_F(RadarPcdFiles, NanMarkerInAnyFloatFieldOfTheFirstPoint) {
  const std::vector<HandPoint> points = EdgePoints();
  for (std::size_t k = 0; k < NuScenesLayout().size(); ++k) {
    if (NuScenesLayout()[k].type != 'F') continue;
    std::vector<HandPoint> marked = points;
    marked[0] = HandPoint(18, 0.0);
    marked[0][k] = std::nan("");
    const RadarPcd pcd =
        ReadRadarPcd(Write("nan.pcd", HandHeader(NuScenesLayout(), 2) + Pack(NuScenesLayout(), marked)));
    EXPECT_TRUE(pcd.empty_by_nan_marker) << NuScenesLayout()[k].name;
    EXPECT_TRUE(pcd.detections.empty()) << NuScenesLayout()[k].name;
  }
  // A NaN in a later point is kept as it is (the filters count it as non-finite).
  const RadarPcd pcd =
      ReadRadarPcd(Write("later.pcd", HandHeader(NuScenesLayout(), 2) + Pack(NuScenesLayout(), points)));
  ASSERT_EQ(pcd.detections.size(), 2U);
  EXPECT_TRUE(std::isnan(pcd.detections[1].y_m));
}

// A record that differs from nuScenes in one SIZE or TYPE (or has another field) is not refused:
// PCL decodes it, and the values are converted by field name, so they equal the direct path's.
TEST_F(RadarPcdFiles, OneSizeOrTypeOffFallsBackToPclWithTheSameValues) {
  const auto [header, body] = FrontHeaderAndBody();
  const RadarPcd direct = ReadRadarPcd(kFront);
  ASSERT_EQ(direct.decoder, PcdBodyDecoder::kNuScenesRecord);
  const std::vector<HandPoint> values = Unpack(body, 125);

  struct Variant {
    const char* name;
    std::size_t field;
    int size;
    char type;
  };
  for (const Variant& v : {Variant{"u1_dyn_prop", 3, 1, 'U'}, Variant{"i4_id", 4, 4, 'I'}, Variant{"f8_x", 0, 8, 'F'},
                           Variant{"f4_invalid_state", 14, 4, 'F'}, Variant{"u2_id", 4, 2, 'U'}}) {
    std::vector<HandField> layout = NuScenesLayout();
    layout[v.field].size = v.size;
    layout[v.field].type = v.type;
    const std::string data = Pack(layout, values);
    const fs::path path = Write(std::string(v.name) + ".pcd", HandHeader(layout, 125) + data);
    const RadarPcd pcd = ReadRadarPcd(path);
    EXPECT_EQ(pcd.decoder, PcdBodyDecoder::kPcl) << v.name;
    ASSERT_EQ(pcd.detections.size(), 125U) << v.name;
    for (std::size_t i = 0; i < 125; ++i) {
      ExpectSameValues(Values(direct.detections[i]), Values(pcd.detections[i]), fmt::format("{} point {}", v.name, i));
    }
  }

  // An extra field after the record goes the same way.
  std::vector<HandField> extra = NuScenesLayout();
  extra.push_back({"snr", 4, 'F'});
  std::vector<HandPoint> with_snr = values;
  for (HandPoint& p : with_snr) p.push_back(42.0);
  const RadarPcd pcd = ReadRadarPcd(Write("extra.pcd", HandHeader(extra, 125) + Pack(extra, with_snr)));
  EXPECT_EQ(pcd.decoder, PcdBodyDecoder::kPcl);
  ASSERT_EQ(pcd.detections.size(), 125U);
  ExpectSameValues(Values(direct.detections[124]), Values(pcd.detections[124]), "extra field");

  // A wider type whose value the member cannot hold is refused, naming field and point.
  std::vector<HandField> wide = NuScenesLayout();
  wide[4] = {"id", 2, 'U'};
  std::vector<HandPoint> big = values;
  big[3][4] = 40000;
  ExpectError(Write("big_id.pcd", HandHeader(wide, 125) + Pack(wide, big)),
              "radar field 'id' of point 3 holds 40000, which does not fit its int16 type");
  std::vector<HandField> floating = NuScenesLayout();
  floating[14] = {"invalid_state", 4, 'F'};
  std::vector<HandPoint> fraction = values;
  fraction[0][14] = 0.5;
  ExpectError(Write("frac.pcd", HandHeader(floating, 125) + Pack(floating, fraction)),
              "radar field 'invalid_state' of point 0 holds 0.5, which does not fit its int8 type");
}

TEST_F(RadarPcdFiles, WriteThenReadRoundTripsInEveryDataFormat) {
  // The writer writes DATA binary; ascii and binary_compressed copies come from PCL's writer.
  // Finite values (PCL's ascii reader has no 'inf'), the int8/int16 extremes, -0, and a NaN that is
  // not in the first point (so a value, not the empty marker).
  const std::vector<HandPoint> values = {
      {1.5, -2.25, 0.125, -128, -32768, -7.5, 0.1, -0.0, 123456.789, -1e30, 127, 4, -1, 31, 17, 7, 0, -100},
      {220.2, 31.5, -0.5, 127, 32767, std::nan(""), -3.0, 2.5, 0.0, 1e-3, -128, 3, 19, -19, 0, 1, 127, -128}};
  std::vector<RadarDetection> detections;
  for (const HandPoint& p : values) {
    RadarDetection d;
    d.x_m = static_cast<float>(p[0]);
    d.y_m = static_cast<float>(p[1]);
    d.z_m = static_cast<float>(p[2]);
    d.dyn_prop = static_cast<std::int8_t>(p[3]);
    d.id = static_cast<std::int16_t>(p[4]);
    d.rcs_dbsm = static_cast<float>(p[5]);
    d.vx_mps = static_cast<float>(p[6]);
    d.vy_mps = static_cast<float>(p[7]);
    d.vx_comp_mps = static_cast<float>(p[8]);
    d.vy_comp_mps = static_cast<float>(p[9]);
    d.is_quality_valid = static_cast<std::int8_t>(p[10]);
    d.ambig_state = static_cast<std::int8_t>(p[11]);
    d.x_rms = static_cast<std::int8_t>(p[12]);
    d.y_rms = static_cast<std::int8_t>(p[13]);
    d.invalid_state = static_cast<std::int8_t>(p[14]);
    d.pdh0 = static_cast<std::int8_t>(p[15]);
    d.vx_rms = static_cast<std::int8_t>(p[16]);
    d.vy_rms = static_cast<std::int8_t>(p[17]);
    detections.push_back(d);
  }

  const fs::path binary = dir_ / "written.pcd";
  WriteRadarPcd(binary, detections);
  EXPECT_EQ(fs::file_size(binary), 4096U + 43U * 2U);
  EXPECT_EQ(Slurp(binary).rfind(HandHeader(NuScenesLayout(), 2), 0), 0U) << "the header of the real files";

  pcl::PCDReader reader;
  pcl::PCLPointCloud2 cloud;
  ASSERT_EQ(reader.read(binary.string(), cloud), 0);
  pcl::PCDWriter writer;
  const fs::path ascii = dir_ / "written_ascii.pcd";
  const fs::path compressed = dir_ / "written_compressed.pcd";
  ASSERT_EQ(writer.writeASCII(ascii.string(), cloud, Eigen::Vector4f::Zero(), Eigen::Quaternionf::Identity(), 9), 0);
  ASSERT_EQ(writer.writeBinaryCompressed(compressed.string(), cloud), 0);

  for (const auto& [path, decoder] :
       {std::pair{binary, PcdBodyDecoder::kNuScenesRecord}, std::pair{ascii, PcdBodyDecoder::kPcl},
        std::pair{compressed, PcdBodyDecoder::kPcl}}) {
    const RadarPcd back = ReadRadarPcd(path);
    EXPECT_EQ(back.decoder, decoder) << path;
    ASSERT_EQ(back.detections.size(), detections.size()) << path;
    for (std::size_t i = 0; i < detections.size(); ++i) {
      ExpectSameValues(Values(detections[i]), Values(back.detections[i]), fmt::format("{} point {}", path.string(), i));
    }
  }
}

}  // namespace
}  // namespace parmg
