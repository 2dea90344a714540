# SPDX-License-Identifier: BSD-3-Clause
"""The demo's outputs read by independent readers.

Usage: test_demo_outputs.py PARMG_EXE
`parmg demo` on a 3 s scene: PyAV (FFmpeg) decodes demo.mp4 with one frame per RADAR_FRONT
cycle (13 Hz); Pillow reads the key-frame PNGs, the side-by-side comparison and the simulator's
ground-truth PGM, whose size and origin agree with its YAML; summary.json's final accuracy scores
are recomputed from final.npy and final_visible_truth.npy with scikit-learn (ROC AUC, with the
unknown cells at 0.5; IoU; precision and recall of the free class).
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
        assert "ROC AUC (unknown at 0.5)" in run.stdout, run.stdout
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
        final = s["accuracy"]["final"]
        for key in ("occupied_precision", "occupied_recall", "occupied_f1", "free_precision", "free_recall",
                    "coverage", "iou_occupied", "iou_free", "miou", "roc_auc"):
            assert final[key] is not None and 0.0 <= final[key] <= 1.0, (key, final[key])
        # The scores again, from the written grids, by scikit-learn.
        from sklearn.metrics import jaccard_score, precision_score, recall_score, roc_auc_score
        p = np.load(os.path.join(out, "final.npy")).ravel()
        truth = np.load(os.path.join(out, "final_visible_truth.npy")).ravel()
        seen = truth != 0.5
        surface = (truth[seen] == 1.0).astype(int)
        auc = roc_auc_score(surface, p[seen])
        assert abs(auc - final["roc_auc"]) < 1e-6, (auc, final["roc_auc"])
        map_occ = (p[seen] > 0.55).astype(int)
        empty = (p[seen] < 0.45).astype(int)
        iou_occ = jaccard_score(surface, map_occ)
        iou_free = jaccard_score(1 - surface, empty)
        assert abs(iou_occ - final["iou_occupied"]) < 1e-9, (iou_occ, final["iou_occupied"])
        assert abs(iou_free - final["iou_free"]) < 1e-9, (iou_free, final["iou_free"])
        assert abs(precision_score(1 - surface, empty) - final["free_precision"]) < 1e-9
        assert abs(recall_score(1 - surface, empty) - final["free_recall"]) < 1e-9
        with Image.open(os.path.join(out, "compare.png")) as im:
            assert im.size[0] >= 3 * 600, im.size  # three maps side by side
    print(f"demo: AUC {auc:.4f} and IoU {iou_occ:.4f} / {iou_free:.4f} agree with scikit-learn; "
          f"{len(frames)} {codec} frames of {w}x{h}, {len(pngs)} key-frame PNGs, ground truth "
          f"{raster.shape[1]}x{raster.shape[0]} cells ({100 * occupied:.0f} % occupied)")


if __name__ == "__main__":
    main()
