# SPDX-License-Identifier: BSD-3-Clause
"""The simulated dataset read by the official nuScenes devkit.

Usage: test_sim_devkit.py PARMG_EXE
`parmg simulate` writes two short scenes; the devkit's NuScenes() loads the tables,
RadarPointCloud / LidarPointCloud parse every file, prev/next chains walk every channel from
each scene's first key frame to its last sweep, every sample has a key frame of every channel,
annotations resolve to boxes, and multi-sweep aggregation (which uses ego poses and calibration)
works.
"""
import os
import subprocess
import sys
import tempfile

import numpy as np
from nuscenes.nuscenes import NuScenes
from nuscenes.utils.data_classes import LidarPointCloud, RadarPointCloud

CHANNELS = ["RADAR_FRONT", "RADAR_FRONT_LEFT", "RADAR_FRONT_RIGHT", "RADAR_BACK_LEFT", "RADAR_BACK_RIGHT", "LIDAR_TOP"]


def main():
    exe = sys.argv[1]
    with tempfile.TemporaryDirectory() as root:
        subprocess.run([exe, "simulate", "--out", root, "--scenes", "2", "--duration", "3", "--seed", "5"], check=True,
                       capture_output=True)
        nusc = NuScenes(version="v1.0-mini", dataroot=root, verbose=False)
        assert len(nusc.scene) == 2, nusc.scene
        RadarPointCloud.disable_filters()
        radar_files = lidar_files = 0
        for sd in nusc.sample_data:
            path = os.path.join(root, sd["filename"])
            if sd["channel"].startswith("RADAR"):
                pc = RadarPointCloud.from_file(path)
                assert pc.points.shape[0] == 18 and 0 < pc.points.shape[1] <= 125, (path, pc.points.shape)
                assert np.all(np.isfinite(pc.points)), path
                radar_files += 1
            else:
                pc = LidarPointCloud.from_file(path)
                assert pc.points.shape[0] == 4 and pc.points.shape[1] > 10000, (path, pc.points.shape)
                assert np.all(np.abs(pc.points[2]) < 30), path
                lidar_files += 1
        assert radar_files == sum(1 for sd in nusc.sample_data if sd["channel"].startswith("RADAR"))
        assert lidar_files == 2 * 60, lidar_files
        total = 0
        for scene in nusc.scene:
            # Samples chain from first to last.
            tokens, token = [], scene["first_sample_token"]
            while token:
                tokens.append(token)
                token = nusc.get("sample", token)["next"]
            assert tokens[-1] == scene["last_sample_token"] and len(tokens) == scene["nbr_samples"] == 6, len(tokens)
            first = nusc.get("sample", tokens[0])
            assert sorted(first["data"]) == sorted(CHANNELS), first["data"].keys()
            for sample_token in tokens:
                sample = nusc.get("sample", sample_token)
                assert sorted(sample["data"]) == sorted(CHANNELS)
                for channel, sd_token in sample["data"].items():
                    sd = nusc.get("sample_data", sd_token)
                    assert sd["is_key_frame"] and abs(sd["timestamp"] - sample["timestamp"]) <= 50000
                for ann in sample["anns"]:
                    box = nusc.get_box(ann)
                    assert np.all(box.wlh > 0.2), box
            # Each channel's chain walks all its sweeps in time order.
            for channel in CHANNELS:
                sd = nusc.get("sample_data", first["data"][channel])
                while sd["prev"]:
                    sd = nusc.get("sample_data", sd["prev"])
                stamps = [sd["timestamp"]]
                while sd["next"]:
                    sd = nusc.get("sample_data", sd["next"])
                    stamps.append(sd["timestamp"])
                    assert nusc.get("sample", sd["sample_token"])["scene_token"] == scene["token"]
                assert all(b > a for a, b in zip(stamps, stamps[1:])), channel
                rate = (len(stamps) - 1) / ((stamps[-1] - stamps[0]) * 1e-6)
                assert abs(rate - (20.0 if channel == "LIDAR_TOP" else 13.0)) < 0.5, (channel, rate)
                total += len(stamps)
            # Multi-sweep aggregation through ego poses and calibration.
            pc, times = RadarPointCloud.from_file_multisweep(nusc, first, "RADAR_FRONT", "LIDAR_TOP", nsweeps=3)
            assert pc.points.shape[1] > 0 and times.shape[1] == pc.points.shape[1]
            _, boxes, _ = nusc.get_sample_data(first["data"]["LIDAR_TOP"])
            assert len(boxes) == len(first["anns"]), (len(boxes), len(first["anns"]))
        assert total == len(nusc.sample_data), (total, len(nusc.sample_data))
    print(f"devkit: 2 scenes, {radar_files} radar and {lidar_files} LiDAR files parsed, {total} sweeps walked")


if __name__ == "__main__":
    main()
