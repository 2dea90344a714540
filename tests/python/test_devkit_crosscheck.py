# SPDX-License-Identifier: BSD-3-Clause
"""Cross-check `parmg inspect --json` against the official nuScenes devkit's RadarPointCloud.

Usage: test_devkit_crosscheck.py PARMG_EXE FIXTURES_DIR
Every real sweep: the devkit's point count under its default filters equals ours, and every
value the devkit returns for the first kept point and the per-field min/max over all points
(filters disabled) equal ours as float32.
"""
import glob
import json
import os
import subprocess
import sys

import numpy as np
from nuscenes.utils.data_classes import RadarPointCloud

FIELDS = ["x", "y", "z", "dyn_prop", "id", "rcs", "vx", "vy", "vx_comp", "vy_comp", "is_quality_valid",
          "ambig_state", "x_rms", "y_rms", "invalid_state", "pdh0", "vx_rms", "vy_rms"]


def inspect(exe, path, *options):
    out = subprocess.run([exe, "inspect", "--json", *options, path], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def main():
    exe, fixtures = sys.argv[1], sys.argv[2]
    files = sorted(glob.glob(os.path.join(fixtures, "nuscenes_radar", "*", "*.pcd")))
    assert len(files) == 3, files
    checks = 0
    for path in files:
        ours = inspect(exe, path, "--max-range", "100000")
        theirs = RadarPointCloud.from_file(path)  # devkit defaults: invalid_state [0], dyn_prop 0..6, ambig_state [3]
        assert ours["kept_by_quality_filters"] == theirs.nbr_points(), (path, ours["kept_by_quality_filters"],
                                                                        theirs.nbr_points())
        everything = RadarPointCloud.from_file(path, invalid_states=list(range(18)), dynprop_states=list(range(8)),
                                               ambig_states=list(range(5)))
        assert ours["points"] == everything.nbr_points() == 125
        for k, name in enumerate(FIELDS):
            column = everything.points[k].astype(np.float32)
            ranges = ours["field_ranges"][k]
            assert ranges["name"] == name
            assert np.float32(ranges["min"]) == column.min(), (path, name, ranges["min"], column.min())
            assert np.float32(ranges["max"]) == column.max(), (path, name, ranges["max"], column.max())
            assert np.float32(ours["first_point"][name]) == column[0], (path, name)
            checks += 3
    print(f"devkit cross-check: {len(files)} files, {checks} values agree")


if __name__ == "__main__":
    main()
