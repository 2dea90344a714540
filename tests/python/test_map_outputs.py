# SPDX-License-Identifier: BSD-3-Clause
"""Reads the outputs of `parmg map` with the tools people use: NumPy (.npy), Pillow (.png/.pgm),
Open3D (.pcd) and octomap-python (.bt), and checks what they hold against each other.

Usage: test_map_outputs.py PARMG_EXE FIXTURES_DIR
"""
import os
import subprocess
import sys
import tempfile

import numpy as np
import octomap
import open3d as o3d
from PIL import Image


def main():
    exe, fixtures = sys.argv[1], sys.argv[2]
    with tempfile.TemporaryDirectory() as out:
        subprocess.run([exe, "map", os.path.join(fixtures, "sequence_street"), "--out", out,
                        "--set", "grid.resolution_m=0.25"], check=True, capture_output=True)
        scene = os.path.join(out, "street")

        p = np.load(os.path.join(scene, "final.npy"))
        assert p.dtype == np.float32 and p.shape == (401, 401), (p.dtype, p.shape)
        assert 0.0 < p.min() and p.max() < 1.0
        assert p[200, 200 - 24] > 0.55 or p[180, 176] > 0.55  # the wall, 6 m to the left
        gray = np.asarray(Image.open(os.path.join(scene, "final.pgm")))
        assert gray.shape == (401, 401)
        assert np.abs(gray.astype(float) - np.round(255 * (1 - p))).max() <= 1
        png = Image.open(os.path.join(scene, "final.png"))
        assert png.size[0] >= 600 and png.mode == "RGB", (png.size, png.mode)

        cloud = o3d.t.io.read_point_cloud(os.path.join(scene, "final.pcd"))
        xyz = cloud.point.positions.numpy()
        prob = cloud.point["probability"].numpy().ravel()
        assert len(xyz) > 1000, len(xyz)
        occupied = prob > 0.55
        assert occupied.any() and (~occupied).any()
        assert np.allclose(xyz[occupied, 2], 1.56) and np.allclose(xyz[~occupied, 2], 0.0)
        assert np.allclose(np.mod(xyz[:, :2] / 0.25, 1.0), 0.5, atol=1e-3)  # cell centres

        tree = octomap.OcTree(0.1)
        assert tree.readBinary(os.path.join(scene, "final.bt").encode())
        assert abs(tree.getResolution() - 0.25) < 1e-9
        assert tree.getNumLeafNodes() <= len(xyz)  # pruning may merge equal siblings
        agree = 0
        for point, occ in zip(xyz[::50], occupied[::50]):
            node = tree.search(point.astype(np.float64))
            assert node is not None, point
            agree += int(tree.isNodeOccupied(node) == bool(occ))
        checked = len(xyz[::50])
        assert agree == checked, (agree, checked)
        print(f"map outputs: npy {p.shape}, pgm, png {png.size}, pcd {len(xyz)} points "
              f"({int(occupied.sum())} occupied), bt {tree.getNumLeafNodes()} leaves; {checked} voxels agree")


if __name__ == "__main__":
    main()
