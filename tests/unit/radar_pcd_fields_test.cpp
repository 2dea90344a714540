// SPDX-License-Identifier: BSD-3-Clause
// The decoder choice: DATA binary with exactly the nuScenes record is decoded from the reader's
// field table; any other record, ascii and binary_compressed by PCL. These tests spell the record
// out themselves, independently of that table.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "parmg/io/radar_pcd.hpp"
#include "radar_pcd_fixture.hpp"

namespace parmg::test {
namespace {

namespace fs = std::filesystem;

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

  fs::path ascii, compressed;
  ASSERT_NO_FATAL_FAILURE(WritePclCopies(binary, "written", ascii, compressed));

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
}  // namespace parmg::test
