// SPDX-License-Identifier: BSD-3-Clause
#include "parmg/io/map_exports.hpp"

#include <cmath>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include <octomap/OcTree.h>
#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>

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

}  // namespace parmg
