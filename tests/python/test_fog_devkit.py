# SPDX-License-Identifier: BSD-3-Clause
"""The foggy dataroots of `parmg fog` read by the official nuScenes devkit.

Usage: test_fog_devkit.py PARMG_EXE
`parmg simulate` writes a short scene and `parmg fog` fogs it at the thesis's four densities. For
each density the devkit's NuScenes() loads the root, LidarPointCloud.from_file reads every
LIDAR_TOP file of every sample (key frames) and from_file_multisweep stacks each key frame with its
sweeps (ego poses and calibration, as the detectors' loaders do); the radar reads as in the input.
Point counts fall with the density, sample by sample; intensities stay on the 0..255 scale.
"""
import os
import subprocess
import sys
import tempfile

import numpy as np
from nuscenes.nuscenes import NuScenes
from nuscenes.utils.data_classes import LidarPointCloud, RadarPointCloud

BETAS = ["0.05", "0.067", "0.084", "0.1"]


def lidar_counts(root):
    """Points per LIDAR_TOP key frame and per 5-sweep stack, by sample token; checks every file."""
    nusc = NuScenes(version="v1.0-mini", dataroot=root, verbose=False)
    assert len(nusc.scene) == 1, nusc.scene
    singles, stacks = {}, {}
    for sample in nusc.sample:
        sd = nusc.get("sample_data", sample["data"]["LIDAR_TOP"])
        pc = LidarPointCloud.from_file(os.path.join(root, sd["filename"]))
        assert pc.points.shape[0] == 4 and pc.points.shape[1] > 1000, (sd["filename"], pc.points.shape)
        assert np.all(np.isfinite(pc.points)), sd["filename"]
        assert pc.points[3].min() >= 0 and pc.points[3].max() <= 255, sd["filename"]
        singles[sample["token"]] = pc.points.shape[1]
        stack, times = LidarPointCloud.from_file_multisweep(nusc, sample, "LIDAR_TOP", "LIDAR_TOP", nsweeps=5)
        assert stack.points.shape[0] == 4 and times.shape[1] == stack.points.shape[1], stack.points.shape
        stacks[sample["token"]] = stack.points.shape[1]
        radar = nusc.get("sample_data", sample["data"]["RADAR_FRONT"])
        RadarPointCloud.disable_filters()
        rpc = RadarPointCloud.from_file(os.path.join(root, radar["filename"]))
        assert rpc.points.shape[0] == 18, rpc.points.shape
    return singles, stacks


def main():
    exe = sys.argv[1]
    with tempfile.TemporaryDirectory() as tmp:
        clear = os.path.join(tmp, "clear")
        foggy = os.path.join(tmp, "foggy")
        subprocess.run([exe, "simulate", "--out", clear, "--duration", "3", "--seed", "9"], check=True,
                       capture_output=True)
        subprocess.run([exe, "fog", clear, "--out", foggy, "--beta", ",".join(BETAS), "--seed", "2"], check=True,
                       capture_output=True)
        before_singles, before_stacks = lidar_counts(clear)
        previous_singles, previous_stacks = before_singles, before_stacks
        for beta in BETAS:
            singles, stacks = lidar_counts(os.path.join(foggy, "beta_" + beta))
            assert singles.keys() == before_singles.keys()
            for token in singles:
                assert singles[token] < previous_singles[token], (beta, token, singles[token], previous_singles[token])
                assert stacks[token] < previous_stacks[token], (beta, token, stacks[token], previous_stacks[token])
            print(f"beta {beta}: {sum(singles.values())} points in {len(singles)} key frames "
                  f"(clear {sum(before_singles.values())})")
            previous_singles, previous_stacks = singles, stacks
    print("ok")


if __name__ == "__main__":
    main()
