// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/io/map_exports.hpp"

#include <cmath>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include <mrpt/io/CFileGZInputStream.h>
#include <mrpt/io/CFileGZOutputStream.h>
#include <mrpt/io/CMemoryStream.h>
#include <mrpt/maps/COccupancyGridMap2D.h>
#include <mrpt/serialization/CArchive.h>
// OctoMap's templates, instantiated here, print progress ("Writing N nodes to output stream...")
// to stderr unless NDEBUG is defined (OCTOMAP_DEBUG, octomap_types.h): silenced in every build,
// before the headers that use it are read (the types header's guard keeps this definition).
#include <octomap/octomap_types.h>
#undef OCTOMAP_DEBUG
#define OCTOMAP_DEBUG(...) static_cast<void>(0)
#include <octomap/OcTree.h>
#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>

#include "parmg/core/error.hpp"
#include "parmg/core/rules.hpp"
#include "parmg/io/map_writers.hpp"

namespace parmg {

namespace fs = std::filesystem;

void WriteSlicesPcd(const fs::path& path, const std::vector<SlicePoint>& cells) {
  pcl::PCLPointCloud2 cloud;
  cloud.height = 1;
  cloud.width = static_cast<std::uint32_t>(cells.size());
  const char* names[] = {"x", "y", "z", "probability"};
  for (std::uint32_t i = 0; i < 4; ++i) {
    pcl::PCLPointField f;
    f.name = names[i];
    f.offset = 4 * i;
    f.datatype = pcl::PCLPointField::FLOAT32;
    f.count = 1;
    cloud.fields.push_back(f);
  }
  cloud.point_step = 16;
  cloud.row_step = cloud.point_step * cloud.width;
  cloud.is_dense = true;
  cloud.data.resize(cells.size() * 16);
  static_assert(sizeof(SlicePoint) == 16, "SlicePoint is four packed floats");
  if (!cells.empty()) std::memcpy(cloud.data.data(), cells.data(), cells.size() * 16);
  WriteFileAtomicallyAt(path, [&](const fs::path& tmp) {
    pcl::PCDWriter writer;
    return writer.writeBinary(tmp.string(), cloud) == 0;
  });
}

void WriteOctoMap(const fs::path& path, const std::vector<SlicePoint>& cells, double resolution_m,
                  float log_odds_limit) {
  if (!(log_odds_limit > 0.0F) || !std::isfinite(log_odds_limit))
    throw std::invalid_argument("WriteOctoMap: the log-odds limit must be positive and finite");
  octomap::OcTree tree(resolution_m);
  // setNodeValue clamps to the tree's thresholds, by default OctoMap's sensor-model ones
  // (p 0.1192 and 0.971, log-odds -2.0 and 3.5), which would clip every converged cell: the
  // map's own limit instead, so the voxels hold what the map holds.
  tree.setClampingThresMin(Probability(-static_cast<double>(log_odds_limit)));
  tree.setClampingThresMax(Probability(static_cast<double>(log_odds_limit)));
  for (const SlicePoint& c : cells) {
    const double p = std::min(std::max(static_cast<double>(c.probability), 1e-6), 1.0 - 1e-6);
    tree.setNodeValue(octomap::point3d(c.x_m, c.y_m, c.z_m), static_cast<float>(Logit(p)), true);
  }
  tree.updateInnerOccupancy();
  const bool binary = path.extension() == ".bt";
  WriteFileAtomicallyAt(path, [&](const fs::path& tmp) {
    if (!binary) return tree.write(tmp.string());
    // OcTree::writeBinary, less its " done." on stderr (printed from inside liboctomap): the
    // maximum-likelihood tree, pruned, after the header AbstractOccupancyOcTree::writeBinaryConst writes.
    tree.toMaxLikelihood();
    tree.prune();
    std::ofstream out(tmp, std::ios::binary);
    out << "# Octomap OcTree binary file"  // AbstractOccupancyOcTree::binaryFileHeader (protected)
        << "\n# (feel free to add / change comments, but leave the first line as it is!)\n#\n"
        << "id " << tree.getTreeType() << "\n"
        << "size " << tree.size() << "\n"
        << "res " << tree.getResolution() << "\n"
        << "data\n";
    tree.writeBinaryData(out);
    out.flush();
    return static_cast<bool>(out);
  });
}

namespace {

using MrptGrid = mrpt::maps::COccupancyGridMap2D;

// MRPT's cells hold integer log-odds: cell k means p = 1 / (1 + exp(-k / K)), K = 16 (the table
// CLogOddsGridMapLUT builds). K read back from MRPT's own table, so the export follows it.
double MrptCellsPerLogOdds() {
  static const double k = [] {
    const double one_cell = Logit(static_cast<double>(MrptGrid::l2p(1)));
    const double cells = std::round(1.0 / one_cell);
    if (!(cells >= 1.0) || std::abs(1.0 / one_cell - cells) > 1e-3)
      throw std::logic_error("MRPT's occupancy cells are not integer log-odds steps of 1/K");
    return cells;
  }();
  return k;
}

MrptGrid::cellType ToMrptCell(float log_odds) {
  const double k = std::round(static_cast<double>(log_odds) * MrptCellsPerLogOdds());
  return static_cast<MrptGrid::cellType>(std::min(std::max(k, static_cast<double>(MrptGrid::OCCGRID_CELLTYPE_MIN)),
                                                  static_cast<double>(MrptGrid::OCCGRID_CELLTYPE_MAX)));
}

}  // namespace

void WriteMrptGridMap(const fs::path& path, const ScrollingLayers& layers) {
  const double res = layers.resolution_m();
  const std::int64_t side = layers.side_cells();
  const auto edge = [res](std::int64_t g) { return static_cast<float>(static_cast<double>(g) * res); };
  MrptGrid grid;
  grid.setSize(edge(layers.origin_x()), edge(layers.origin_x() + side), edge(layers.origin_y()),
               edge(layers.origin_y() + side), static_cast<float>(res), 0.5F);
  if (static_cast<std::int64_t>(grid.getSizeX()) != side || static_cast<std::int64_t>(grid.getSizeY()) != side)
    throw std::logic_error("WriteMrptGridMap: MRPT resized the window");
  // MRPT's cell (cx, cy) is world cell (origin_x + cx, origin_y + cy): x and y grow with the
  // indices, and its centre x_min + (cx + 0.5)·res is ours. The shown value, as everywhere.
  for (std::int64_t cy = 0; cy < side; ++cy) {
    MrptGrid::cellType* row = grid.getRow(static_cast<int>(cy));
    for (std::int64_t cx = 0; cx < side; ++cx) {
      const std::size_t slot = layers.Slot(layers.origin_x() + cx, layers.origin_y() + cy);
      row[cx] = ToMrptCell(ShownLogOdds(layers.static_layer()[slot], layers.dynamic_layer()[slot]));
    }
  }
  // MRPT's serialization in memory first: CFileGZOutputStream::close() drops gzclose's error, so
  // the file is read back and compared (a full disk shows as a short or broken file).
  mrpt::io::CMemoryStream bytes;
  mrpt::serialization::archiveFrom(bytes) << grid;
  const auto* data = static_cast<const char*>(bytes.getRawBufferData());
  const auto size = static_cast<std::size_t>(bytes.getTotalBytesCount());
  WriteFileAtomicallyAt(path, [&](const fs::path& tmp) {
    {
      mrpt::io::CFileGZOutputStream out;
      if (!out.open(tmp.string(), 1)) return false;
      if (out.Write(data, size) != size) return false;
      out.close();
    }
    mrpt::io::CFileGZInputStream in;
    if (!in.open(tmp.string())) return false;
    std::string back(size + 1, '\0');
    std::size_t got = 0, n = 0;
    while (got < back.size() && (n = in.Read(&back[got], back.size() - got)) > 0) got += n;
    return got == size && std::memcmp(back.data(), data, size) == 0;
  });
}

}  // namespace parmg
