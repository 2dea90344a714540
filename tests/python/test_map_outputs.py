# SPDX-License-Identifier: BSD-3-Clause
"""Reads the outputs of `parmg map` with the tools people use: NumPy (.npy), Pillow (.png/.pgm),
Open3D (.pcd) and octomap-python (.bt, .ot), and checks what they hold against each other: the
.ot's probabilities are final.pcd's to 1e-6, converged cells at the map's +-7 log-odds included.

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


LIMIT = 7.0  # layers.log_odds_limit of the default config


def ot_against_pcd(scene):
    """Every final.pcd point's probability, as octomap-python reads it from final.ot; returns the
    pcd's probabilities and the .ot's."""
    cloud = o3d.t.io.read_point_cloud(os.path.join(scene, "final.pcd"))
    xyz = cloud.point.positions.numpy().astype(np.float64)
    prob = cloud.point["probability"].numpy().ravel().astype(np.float64)
    tree = octomap.OcTree.read(os.path.join(scene, "final.ot"))
    assert isinstance(tree, octomap.OcTree), type(tree)
    read = np.empty_like(prob)
    for i, point in enumerate(xyz):
        node = tree.search(point)
        assert node is not None, point
        read[i] = node.getOccupancy()
    return prob, read


def converged_cells(exe, out):
    """A short simulated scene, mapped with stronger free evidence so that free cells reach the
    limit too: the .ot holds the cells at -7 and +7 as final.pcd does (OctoMap's default clamping
    would read them back at 0.1192 and 0.971)."""
    data = os.path.join(out, "sim")
    subprocess.run([exe, "simulate", "--out", data, "--duration", "4", "--no-lidar"], check=True,
                   capture_output=True)
    subprocess.run([exe, "map", data, "--out", os.path.join(out, "sim_map"),
                    "--set", "sensor_model.params.p_free_near=0.3",
                    "--set", "sensor_model.params.free_range_scale_m=1000"], check=True, capture_output=True)
    prob, read = ot_against_pcd(os.path.join(out, "sim_map", "scene-0001"))
    logit = np.log(prob / (1 - prob))
    # At the limit: within the float logistic's error of +-7 (1e-6 relative in p).
    at_max, at_min = logit > LIMIT - 2e-3, logit < -LIMIT + 2e-3
    assert at_max.sum() >= 10 and at_min.sum() >= 10, (at_max.sum(), at_min.sum())
    assert np.abs(logit).max() < LIMIT + 2e-3, np.abs(logit).max()
    worst = np.abs(read - prob).max()
    assert worst < 1e-6, worst
    for cells, limit in ((at_max, LIMIT), (at_min, -LIMIT)):
        assert np.abs(read[cells] - 1 / (1 + np.exp(-limit))).max() < 2e-6, limit
    return len(prob), int(at_max.sum()), int(at_min.sum()), worst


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
        pcd_p, ot_p = ot_against_pcd(scene)
        assert np.abs(ot_p - pcd_p).max() < 1e-6, np.abs(ot_p - pcd_p).max()
        print(f"map outputs: npy {p.shape}, pgm, png {png.size}, pcd {len(xyz)} points "
              f"({int(occupied.sum())} occupied), bt {tree.getNumLeafNodes()} leaves; {checked} voxels agree; "
              f"ot = pcd to {np.abs(ot_p - pcd_p).max():.1e}")
        n, hi, lo, worst = converged_cells(exe, out)
        print(f"simulated scene: ot = pcd to {worst:.1e} over {n} cells, {hi} at +{LIMIT:g} and {lo} at "
              f"-{LIMIT:g} log-odds")


if __name__ == "__main__":
    main()
