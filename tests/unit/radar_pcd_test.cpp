// SPDX-License-Identifier: BSD-3-Clause
// The PCD reader and writer on the real nuScenes sweeps and on variants of them: the values read,
// the header checks and their errors, ascii and binary_compressed copies, the writer's bytes.
// The decoder choice and the field table on hand-made records: radar_pcd_fields_test.cpp.
#include "parmg/io/radar_pcd.hpp"

#include <algorithm>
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

#include "parmg/core/error.hpp"
#include "parmg/core/radar_filter.hpp"
#include "parmg/io/radar_pcd_fields.hpp"
#include "radar_pcd_fixture.hpp"

namespace parmg::test {
namespace {

namespace fs = std::filesystem;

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
    for (std::size_t i = 0; i < 18; ++i) EXPECT_EQ(pcd.header.fields[i].name, kNuScenesRadarFields[i].name);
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
  fs::path ascii, compressed;
  ASSERT_NO_FATAL_FAILURE(WritePclCopies(kFront, "front", ascii, compressed));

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
  fs::path ascii, compressed;
  ASSERT_NO_FATAL_FAILURE(WritePclCopies(kFront, "corrupt", ascii, compressed));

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
  // A block that claims more than LZF can unpack from it: refused before PCL allocates the claim.
  std::string c_header = c.substr(0, data);
  c_header =
      Replace(Replace(Replace(c_header, "FIELDS x", "FIELDS pad x"), "SIZE 4", "SIZE 4 4"), "TYPE F", "TYPE F F");
  c_header = Replace(Replace(Replace(c_header, "COUNT 1", "COUNT 600000000 1"), "WIDTH 125", "WIDTH 1"), "POINTS 125",
                     "POINTS 1");
  std::string claim = c_header + std::string(8 + 16, '\0');
  const std::uint32_t sizes[2] = {16, 43 + 4 * 600000000U};
  std::memcpy(claim.data() + c_header.size(), sizes, sizeof sizes);
  ExpectError(Write("c_claim.pcd", claim),
              "binary_compressed block of 16 bytes claims to unpack to 2400000043, more than LZF can");
}

// An ascii file of the radar record with 'extra' fields first and one point per line of 'points'
// (POINTS counts the lines that are not empty).
std::string AsciiPcd(const std::vector<std::string>& points, const std::string& extra_fields = "",
                     const std::string& extra_sizes = "", const std::string& extra_types = "") {
  const auto n = std::count_if(points.begin(), points.end(), [](const std::string& p) { return !p.empty(); });
  return fmt::format(
      "VERSION 0.7\nFIELDS {}x y z dyn_prop id rcs vx vy vx_comp vy_comp is_quality_valid ambig_state x_rms y_rms "
      "invalid_state pdh0 vx_rms vy_rms\nSIZE {}4 4 4 1 2 4 4 4 4 4 1 1 1 1 1 1 1 1\n"
      "TYPE {}F F F I I F F F F F I I I I I I I I\nWIDTH {}\nHEIGHT 1\nPOINTS {}\nDATA ascii\n{}",
      extra_fields, extra_sizes, extra_types, n, n, fmt::join(points, "\n"));
}

TEST_F(RadarPcdFiles, AsciiValuesThatPclWouldMisreadAreRefused) {
  // PCL's ascii decoder would wrap 300 in an I1, read 0x10 as 0 or 16, "nan" in an integer field
  // as 0, 1.5 as 1, 1e2 as 1, and a blank line as a point of zeros: each is an error naming the
  // point, the token and the field.
  const std::string ok = "1 2 0 3 7 5 0 0 0.5 -0.5 1 3 19 19 0 1 16 3";
  const auto with = [&](std::size_t field, const std::string& token) {
    std::vector<std::string> t;
    for (std::size_t start = 0, end = 0; end != std::string::npos; start = end + 1) {
      end = ok.find(' ', start);
      t.push_back(ok.substr(start, end == std::string::npos ? std::string::npos : end - start));
    }
    t[field] = token;
    return fmt::format("{}", fmt::join(t, " "));
  };
  ExpectError(Write("int8_300.pcd", AsciiPcd({ok, with(3, "300")})),
              "ascii point 1 holds '300', which is not an integer in [-128, 127] (field 'dyn_prop' is I1)");
  ExpectError(Write("int8_hex.pcd", AsciiPcd({with(14, "0x10")})),
              "holds '0x10', which is not an integer in [-128, 127] (field 'invalid_state' is I1)");
  ExpectError(Write("float_hex.pcd", AsciiPcd({with(0, "0x10")})),
              "holds '0x10', which is not a number (field 'x' is F4)");
  ExpectError(Write("int_nan.pcd", AsciiPcd({with(4, "nan")})),
              "holds 'nan', which is not an integer in [-32768, 32767] (field 'id' is I2)");
  ExpectError(Write("int_fraction.pcd", AsciiPcd({with(4, "1.5")})), "holds '1.5', which is not an integer");
  ExpectError(Write("int_exponent.pcd", AsciiPcd({with(3, "1e2")})), "holds '1e2', which is not an integer");
  ExpectError(Write("float_overflow.pcd", AsciiPcd({with(1, "1e39")})),
              "holds '1e39', which does not fit field 'y' (F4)");
  ExpectError(Write("unsigned_minus.pcd", AsciiPcd({"-5 " + ok}, "snr ", "2 ", "U ")),
              "holds '-5', which is not an integer in [0, 65535] (field 'snr' is U2)");
  ExpectError(Write("blank_line.pcd", AsciiPcd({ok, "  ", ok})), "ascii point 1 has 0 values, expected 18");
  ExpectError(Write("crlf_blank.pcd", AsciiPcd({ok + "\r", "\r", ok + "\r"})), "ascii point 1 has 0 values");
}

TEST_F(RadarPcdFiles, AsciiNumbersThatPclReadsAsWrittenPass) {
  const RadarPcd pcd =
      ReadRadarPcd(Write("forms.pcd", AsciiPcd({"+3 .5 5. -0 +7 -0 1e-3 INF -inf 2.5E+2 -1 -128 127 007 0 0 1 16 3\r",
                                                "", "1 1.5 -2 0 1 -32768 0 0 0 nan 0 1 3 19 19 0 1 16 3"},
                                               "snr ", "4 ", "U ") +
                                          "\n"));
  ASSERT_EQ(pcd.detections.size(), 2U);  // the empty line between the points is skipped, as PCL does
  const RadarDetection& d = pcd.detections[0];
  EXPECT_EQ(d.x_m, 0.5F);  // snr, an extra field, comes first
  EXPECT_EQ(d.y_m, 5.0F);
  EXPECT_EQ(d.dyn_prop, 7);
  EXPECT_EQ(d.id, 0);
  EXPECT_EQ(d.rcs_dbsm, 0.001F);
  EXPECT_EQ(d.vx_mps, std::numeric_limits<float>::infinity());
  EXPECT_EQ(d.vy_mps, -std::numeric_limits<float>::infinity());
  EXPECT_EQ(d.vx_comp_mps, 250.0F);
  EXPECT_EQ(d.is_quality_valid, -128);
  EXPECT_EQ(d.ambig_state, 127);
  EXPECT_EQ(d.x_rms, 7);
  EXPECT_EQ(pcd.detections[1].id, -32768);
  EXPECT_TRUE(std::isnan(pcd.detections[1].vx_comp_mps));  // a value, not the empty marker: not the first point
}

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
}  // namespace parmg::test
