# SPDX-License-Identifier: BSD-3-Clause
"""A fused dataroot read by the official nuScenes devkit, and its radar points checked against an
independent transform of the map's cells.

Usage: test_fuse_devkit.py PARMG_EXE
1. `parmg simulate` writes a scene; `parmg fuse` fuses it (causal sync, the thesis's x2 blocks of
   0.15 m cells). The devkit's NuScenes() loads the fused root and LidarPointCloud.from_file reads
   every LIDAR_TOP file: the LiDAR's points come first, unchanged, then the radar map's.
2. The map's cells come from `parmg map` on the same sweeps up to the chosen LiDAR sweep (a copy
   of the tables without the radar sweeps after it), at 0.15 m: its final.pcd holds every known
   world cell with its probability. This test pools them into 0.3 m blocks itself (the mean of the
   four probabilities, unknown = 0.5), keeps the blocks above the band inside the ego view, and
   puts the fused file's radar points into the world through the devkit's calibration and ego
   pose: each lands on a block centre at the two-slice height, and the two sets of blocks are the
   same.
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np
from nuscenes.nuscenes import NuScenes
from nuscenes.utils.data_classes import LidarPointCloud
from pyquaternion import Quaternion

CELL = 0.15
BLOCK = 0.30
BAND_HIGH = 0.55
EDGE = 100.0
REFERENCE_IN_EGO = np.array([1.3, 0.0, 1.56])  # config/nuscenes.yaml's reference view


def read_pcd(path):
    """A binary PCD of float32 fields x y z probability (final.pcd)."""
    with open(path, "rb") as f:
        data = f.read()
    end = data.index(b"DATA binary\n") + len(b"DATA binary\n")
    header = data[:end].decode()
    assert "FIELDS x y z probability" in header, header
    return np.frombuffer(data[end:], dtype=np.float32).reshape(-1, 4)


def expected_blocks(cells, pose):
    """Blocks of 2 x 2 cells above the band whose centre lies in the ego view at 'pose'; and the
    blocks too near the band to decide (a cell in the band is not in final.pcd: it counts 0.5
    here, off by at most 0.05 / 4 for each such cell)."""
    gx = np.floor(cells[:, 0] / CELL + 1e-6).astype(np.int64)
    gy = np.floor(cells[:, 1] / CELL + 1e-6).astype(np.int64)
    sums, counts = {}, {}
    for x, y, p in zip(gx, gy, cells[:, 3]):
        key = (x // 2, y // 2)
        sums[key] = sums.get(key, 0.0) + float(p)
        counts[key] = counts.get(key, 0) + 1
    rot = Quaternion(pose["rotation"]).rotation_matrix
    yaw = np.arctan2(rot[1, 0], rot[0, 0])
    ref = rot @ REFERENCE_IN_EGO + np.array(pose["translation"])
    c, s = np.cos(yaw), np.sin(yaw)
    sure, unsure = set(), set()
    for key, total in sums.items():
        n = counts[key]
        p = (total + 0.5 * (4 - n)) / 4.0
        cx, cy = (key[0] + 0.5) * BLOCK, (key[1] + 0.5) * BLOCK
        rx, ry = cx - ref[0], cy - ref[1]
        if abs(c * rx + s * ry) > EDGE / 2 or abs(-s * rx + c * ry) > EDGE / 2:
            continue
        margin = 0.05 / 4 * (4 - n) + 1e-4
        if abs(p - BAND_HIGH) <= margin or abs(abs(c * rx + s * ry) - EDGE / 2) < 1e-3 or abs(abs(-s * rx + c * ry) - EDGE / 2) < 1e-3:
            unsure.add(key)
        elif p > BAND_HIGH:
            sure.add(key)
    return sure, unsure


def main():
    exe = sys.argv[1]
    with tempfile.TemporaryDirectory() as tmp:
        sim = os.path.join(tmp, "sim")
        fused = os.path.join(tmp, "fused")
        subprocess.run([exe, "simulate", "--out", sim, "--scenes", "1", "--duration", "6", "--seed", "3"], check=True,
                       capture_output=True)
        r = subprocess.run([exe, "fuse", sim, "--out", fused], capture_output=True, text=True)
        assert r.returncode == 0, r.stderr

        nusc = NuScenes(version="v1.0-mini", dataroot=fused, verbose=False)
        lidar = sorted((sd for sd in nusc.sample_data if sd["channel"] == "LIDAR_TOP"), key=lambda sd: sd["timestamp"])
        assert len(lidar) == 120, len(lidar)
        with open(os.path.join(fused, "parmg_fusion", "scene-0001", "alignment.csv")) as f:
            rows = {line.split(",")[0]: line.strip().split(",") for line in f.readlines()[1:]}
        radar_total = 0
        for sd in lidar:
            pc = LidarPointCloud.from_file(os.path.join(fused, sd["filename"]))
            raw = np.fromfile(os.path.join(fused, sd["filename"]), dtype=np.float32).reshape(-1, 5)
            clear = np.fromfile(os.path.join(sim, sd["filename"]), dtype=np.float32).reshape(-1, 5)
            assert pc.points.shape == (4, raw.shape[0]), (pc.points.shape, raw.shape)
            # The LiDAR's points first, byte for byte; then only radar points (ring -1).
            assert np.array_equal(raw[: len(clear)], clear), sd["filename"]
            assert np.all(raw[len(clear):, 4] == -1.0), sd["filename"]
            assert int(rows[sd["token"]][4]) == raw.shape[0] - len(clear), sd["token"]
            radar_total += raw.shape[0] - len(clear)
        assert radar_total > 50 * len(lidar), radar_total  # the map fills up: thousands a sweep by the end
        # The radar files are the input's own (hard links).
        radar = next(sd for sd in nusc.sample_data if sd["channel"] == "RADAR_FRONT")
        assert os.stat(os.path.join(fused, radar["filename"])).st_ino == os.stat(os.path.join(sim, radar["filename"])).st_ino

        # The last LiDAR sweep, against parmg map on the radar sweeps up to it.
        sd = lidar[-1]
        cut = os.path.join(tmp, "cut")
        os.makedirs(os.path.join(cut, "v1.0-mini"))
        for name in os.listdir(os.path.join(sim, "v1.0-mini")):
            shutil.copy(os.path.join(sim, "v1.0-mini", name), os.path.join(cut, "v1.0-mini", name))
        with open(os.path.join(sim, "v1.0-mini", "sample_data.json")) as f:
            rows_sd = json.load(f)
        kept = [x for x in rows_sd if not (x["filename"].find("RADAR") >= 0 and x["timestamp"] > sd["timestamp"])]
        assert len(kept) < len(rows_sd)
        with open(os.path.join(cut, "v1.0-mini", "sample_data.json"), "w") as f:
            json.dump(kept, f)
        for folder in ("samples", "sweeps"):
            os.symlink(os.path.join(sim, folder), os.path.join(cut, folder))
        m = subprocess.run([exe, "map", cut, "--out", os.path.join(tmp, "map"), "--set", "grid.resolution_m=0.15"],
                           capture_output=True, text=True)
        assert m.returncode == 0, m.stderr
        cells = read_pcd(os.path.join(tmp, "map", "scene-0001", "final.pcd"))
        pose = nusc.get("ego_pose", sd["ego_pose_token"])
        sure, unsure = expected_blocks(cells, pose)

        raw = np.fromfile(os.path.join(fused, sd["filename"]), dtype=np.float32).reshape(-1, 5)
        points = raw[raw[:, 4] == -1.0]
        pc = LidarPointCloud(np.vstack([points[:, :4].T.astype(np.float64)]))
        cs = nusc.get("calibrated_sensor", sd["calibrated_sensor_token"])
        pc.rotate(Quaternion(cs["rotation"]).rotation_matrix)
        pc.translate(np.array(cs["translation"]))
        pc.rotate(Quaternion(pose["rotation"]).rotation_matrix)
        pc.translate(np.array(pose["translation"]))
        world = pc.points[:3].T
        # On block centres, at the reference view's height.
        frac = world[:, :2] / BLOCK - 0.5
        assert np.max(np.abs(frac - np.round(frac))) * BLOCK < 2e-3, np.max(np.abs(frac - np.round(frac))) * BLOCK
        assert np.max(np.abs(world[:, 2] - (REFERENCE_IN_EGO[2] + pose["translation"][2]))) < 2e-3
        got = {(int(np.floor(x / BLOCK)), int(np.floor(y / BLOCK))) for x, y in world[:, :2]}
        assert len(got) == len(points), "one point a block"
        missing = (sure - got)
        extra = (got - sure - unsure)
        assert len(sure) > 500, len(sure)
        assert not missing and not extra, (len(sure), len(got), len(missing), len(extra), sorted(missing)[:5],
                                           sorted(extra)[:5])
        print(f"fused root read by the devkit: {len(lidar)} LiDAR sweeps, {radar_total} radar points; the last sweep's "
              f"{len(points)} radar points are the {len(sure)} occupied blocks of parmg map's final.pcd "
              f"(+{len(unsure & got)} of {len(unsure)} too near the band or the view's edge to decide)")


if __name__ == "__main__":
    main()
