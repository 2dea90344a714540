# SPDX-License-Identifier: BSD-3-Clause
"""SSIM and PIQE of parmg::study against scikit-image and pypiqe (docs/image-quality.md).

Usage: test_image_quality.py PARMG_IMAGE_QUALITY_TOOL
Varied images (smooth random fields, occupancy-map-like scenes of blobs, lines and large areas at
0.5, 64×64 to 801×801, square and not, a map against noisy, blurred and shifted copies of itself)
go to the tool as raw files; its SSIM must match skimage.metrics.structural_similarity (Gaussian
σ = 1.5 with population covariance, and the uniform 7×7 default with sample covariance) and its
PIQE pypiqe.piqe, each to 1e-3; PIQE's block counts must match pypiqe's masks exactly. The worst
differences and the time of an 801×801 SSIM and PIQE are printed.
"""
import os
import struct
import subprocess
import sys
import tempfile

import cv2
import numpy as np
from pypiqe import piqe
from skimage.metrics import structural_similarity

TOLERANCE = 1e-3


def write(path, image):
    image = np.ascontiguousarray(image, dtype="<f8")
    with open(path, "wb") as f:
        f.write(struct.pack("<qq", *image.shape))
        f.write(image.tobytes())


def run(exe, *args):
    done = subprocess.run([exe, *args], check=True, capture_output=True, text=True)
    return done.stdout.split(), float(done.stderr.strip().splitlines()[-1])


def smooth_random(rng, rows, cols, sigma):
    field = cv2.GaussianBlur(rng.standard_normal((rows, cols)), (0, 0), sigma)
    field = (field - field.min()) / (field.max() - field.min())
    return 255.0 * field


def occupancy_map(rng, rows, cols):
    """Unknown (0.5) everywhere, a free wedge ahead, occupied blobs and wall lines, as probability × 255."""
    p = np.full((rows, cols), 0.5)
    yy, xx = np.mgrid[0:rows, 0:cols]
    cy, cx = rows / 2.0, cols / 2.0
    angle = np.arctan2(cx - xx, cy - yy)
    radius = np.hypot(yy - cy, xx - cx)
    free = (np.abs(angle) < 0.7) & (radius < 0.45 * min(rows, cols))
    p[free] = 0.12 + 0.05 * rng.random(np.count_nonzero(free))
    for _ in range(int(rng.integers(5, 25))):
        by, bx = rng.integers(0, rows), rng.integers(0, cols)
        s = rng.uniform(1.0, max(2.0, min(rows, cols) / 40.0))
        blob = np.exp(-((yy - by) ** 2 + (xx - bx) ** 2) / (2 * s * s))
        p = np.maximum(p, 0.5 + 0.49 * blob * (blob > 0.05))
    walls = np.zeros((rows, cols), np.uint8)
    for _ in range(int(rng.integers(2, 6))):
        pt = lambda: (int(rng.integers(0, cols)), int(rng.integers(0, rows)))
        cv2.line(walls, pt(), pt(), 1, int(rng.integers(1, 4)))
    p[walls > 0] = 0.95
    return 255.0 * p


def cases(rng):
    """(name, image, other) pairs: SSIM of the two, PIQE of the first."""
    out = []
    for rows, cols in [(64, 64), (100, 100), (128, 96), (200, 333), (401, 401), (257, 130)]:
        out.append((f"smooth {rows}x{cols}", smooth_random(rng, rows, cols, 3.0),
                    smooth_random(rng, rows, cols, 3.0)))
    for rows, cols in [(64, 64), (101, 101), (200, 200), (201, 150), (401, 401), (801, 801), (160, 800)]:
        m = occupancy_map(rng, rows, cols)
        noisy = np.clip(m + rng.normal(0, 8, m.shape), 0, 255)
        blurred = cv2.GaussianBlur(m, (0, 0), 1.2)
        shifted = np.roll(m, (2, -3), axis=(0, 1))
        # A coarser map of the same scene brought back to this grid: area average, then repeat.
        coarse = cv2.resize(cv2.resize(m, (cols // 4, rows // 4), interpolation=cv2.INTER_AREA), (cols, rows),
                            interpolation=cv2.INTER_NEAREST)
        out += [(f"map {rows}x{cols} vs noisy", m, noisy), (f"map {rows}x{cols} blurred", blurred, m),
                (f"map {rows}x{cols} shifted", shifted, m), (f"map {rows}x{cols} coarse", coarse, m),
                (f"map {rows}x{cols} uint8", np.round(m), noisy)]
    out.append(("flat 0.5", np.full((96, 80), 127.5), np.full((96, 80), 127.5)))
    out.append(("all zero", np.zeros((64, 64)), np.full((64, 64), 1.0)))
    out.append(("salt and pepper", 255.0 * (rng.random((120, 90)) > 0.5), 255.0 * (rng.random((120, 90)) > 0.5)))
    return out


def main():
    exe = sys.argv[1]
    rng = np.random.default_rng(17)
    worst = {"ssim gaussian": 0.0, "ssim uniform": 0.0, "piqe": 0.0}
    timings = {}
    failures = []
    with tempfile.TemporaryDirectory() as tmp:
        a_path, b_path = os.path.join(tmp, "a.bin"), os.path.join(tmp, "b.bin")
        for name, a, b in cases(rng):
            write(a_path, a)
            write(b_path, b)
            for window, kwargs in (("gaussian", dict(gaussian_weights=True, sigma=1.5, use_sample_covariance=False)),
                                   ("uniform", dict(win_size=7, use_sample_covariance=True))):
                expected = structural_similarity(a, b, data_range=255.0, **kwargs)
                out, ms = run(exe, "ssim", a_path, b_path, window, "255")
                delta = abs(float(out[0]) - expected)
                worst[f"ssim {window}"] = max(worst[f"ssim {window}"], delta)
                if a.shape == (801, 801) and window == "gaussian":
                    timings["ssim 801x801"] = min(ms, timings.get("ssim 801x801", ms))
                if not delta <= TOLERANCE:
                    failures.append(f"{name}: SSIM {window} {out[0]} against skimage {expected!r}")
            with np.errstate(divide="ignore", invalid="ignore"):
                score, artifacts, noise, activity = piqe(a.copy())
            if name.endswith("uint8"):  # pypiqe divides a uint8 image by its maximum into float64: the same
                assert piqe(a.astype(np.uint8))[0] == score, name
            out, ms = run(exe, "piqe", a_path)
            delta = abs(float(out[0]) - score)
            worst["piqe"] = max(worst["piqe"], delta)
            if a.shape == (801, 801):
                timings["piqe 801x801"] = min(ms, timings.get("piqe 801x801", ms))
            # pypiqe's masks are per pixel over the unpadded image; count blocks on their top-left pixels.
            counts = [int(m[::16, ::16].sum()) for m in (activity, artifacts, noise)]
            if not delta <= TOLERANCE or [int(v) for v in out[1:]] != counts:
                failures.append(f"{name}: PIQE {out} against pypiqe {score!r} {counts}")
            print(f"{name:28s} PIQE {score:8.4f}  blocks active/artifact/noise {counts}")
    for key, value in worst.items():
        print(f"worst |delta| {key}: {value:.3g}")
    for key, value in timings.items():
        print(f"time {key}: {value:.1f} ms")
    if failures:
        print("\n".join(failures))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
