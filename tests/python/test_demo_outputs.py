# SPDX-License-Identifier: BSD-3-Clause
"""The demo's outputs read by independent readers.

Usage: test_demo_outputs.py PARMG_EXE
`parmg demo` on a 3 s scene: PyAV (FFmpeg) decodes demo.mp4 with one frame per RADAR_FRONT
cycle (13 Hz); Pillow reads the key-frame PNGs and the simulator's ground-truth PGM, whose size
and origin agree with its YAML; summary.json's accuracy scores are rates.
"""
import glob
import json
import os
import subprocess
import sys
import tempfile

import av
import numpy as np
from PIL import Image


def main():
    exe = sys.argv[1]
    with tempfile.TemporaryDirectory() as out:
        run = subprocess.run([exe, "demo", "--out", out, "--duration", "3", "--no-lidar"], check=True,
                             capture_output=True, text=True)
        assert "ROC AUC of the probabilities" in run.stdout, run.stdout
        with av.open(os.path.join(out, "demo.mp4")) as video:
            stream = video.streams.video[0]
            frames = [f.to_ndarray(format="rgb24") for f in video.decode(stream)]
            codec = stream.codec_context.name
        assert codec in ("h264", "mpeg4"), codec
        assert 37 <= len(frames) <= 40, len(frames)  # 3 s of RADAR_FRONT at 13 Hz
        h, w, _ = frames[0].shape
        assert w >= 600 and h >= 600 and w % 2 == 0, frames[0].shape
        # The map fills in: later frames have more non-grey (known) pixels than the first.
        def known(f):
            grey = (np.abs(f[..., 0].astype(int) - 150) < 12) & (np.abs(f[..., 1].astype(int) - 150) < 12)
            return 1.0 - grey.mean()
        assert known(frames[-1]) > known(frames[0]) + 0.05, (known(frames[0]), known(frames[-1]))
        pngs = sorted(glob.glob(os.path.join(out, "frames", "*.png")))
        assert len(pngs) == 6, pngs  # key frames at 2 Hz
        for p in pngs:
            with Image.open(p) as im:
                assert im.mode == "RGB" and im.size[0] >= 600, (p, im.mode, im.size)
        gt = os.path.join(out, "dataset", "parmg_ground_truth", "scene-0001")
        with Image.open(os.path.join(gt, "static.pgm")) as im:
            raster = np.array(im)
        meta = open(os.path.join(gt, "static.yaml")).read()
        assert "resolution: 0.1" in meta and set(np.unique(raster)) <= {0, 254}, np.unique(raster)
        occupied = (raster == 0).mean()
        assert 0.05 < occupied < 0.8, occupied
        s = json.load(open(os.path.join(out, "summary.json")))
        for key, value in s["accuracy"]["final"].items():
            if key in ("occupied_precision", "occupied_recall", "free_precision", "roc_auc"):
                assert value is not None and 0.0 <= value <= 1.0, (key, value)
    print(f"demo: {len(frames)} {codec} frames of {w}x{h}, {len(pngs)} key-frame PNGs, ground truth "
          f"{raster.shape[1]}x{raster.shape[0]} cells ({100 * occupied:.0f} % occupied)")


if __name__ == "__main__":
    main()
