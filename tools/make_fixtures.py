#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Writes the small input fixtures of the `parmg map` tests (deterministic; run from the repo root):

tests/fixtures/sequence_street/   a plain sequence directory: two radars, 3 s of driving past a wall
tests/fixtures/sequence_umrr/     a sequence directory of two UMRR-type corner radars reporting polar
                                  detections (range, azimuth, elevation, radial speed, RCS in m²)
tests/fixtures/nuscenes_mini/     a nuScenes-layout dataroot of two scenes whose sweeps are copies of
                                  the three real sweeps in tests/fixtures/nuscenes_radar (poses made up)
Only the Python standard library is used.
"""
import json
import math
import os
import random
import shutil

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "fixtures")


def sequence_street():
    out = os.path.join(ROOT, "sequence_street")
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "sequence.yaml"), "w") as f:
        f.write("# Two radars on a vehicle driving 3 s at 5 m/s past a wall 6 m to its left and two poles.\n"
                "name: street\n"
                "sensors:\n"
                "  - {name: FRONT, translation: [3.4, 0.0, 0.5], rotation: [1, 0, 0, 0]}\n"
                "  - {name: LEFT, translation: [2.4, 0.8, 0.7], rotation: [0.7071067811865476, 0, 0, 0.7071067811865476]}\n")
    with open(os.path.join(out, "ego_poses.csv"), "w") as f:
        f.write("timestamp_us,x,y,z,qw,qx,qy,qz\n")
        for k in range(0, 41):  # 10 Hz poses over 4 s
            f.write(f"{k * 100000},{0.5 * k:.3f},0,0,1,0,0,0\n")
    rng = random.Random(3)
    world = [(x * 0.5, 6.0, 5.0) for x in range(0, 80)] + [(12.0, -4.0, 10.0), (24.0, -4.0, 10.0)]
    mounts = {"FRONT": (3.4, 0.0, 0.0), "LEFT": (2.4, 0.8, math.pi / 2)}
    with open(os.path.join(out, "detections.csv"), "w") as f:
        f.write("timestamp_us,sensor,x,y,z,rcs,vx_comp,vy_comp,dyn_prop,ambig_state,invalid_state\n")
        for cycle in range(39):  # 13 Hz, 3 s
            for s, (sensor, (mx, my, myaw)) in enumerate(sorted(mounts.items())):
                t = cycle * 76923 + s * 20000
                ego_x = 5.0 * t / 1e6
                sx, sy = ego_x + mx, my
                seen = []
                for (wx, wy, rcs) in world:
                    dx, dy = wx - sx, wy - sy
                    u = math.cos(myaw) * dx + math.sin(myaw) * dy
                    v = -math.sin(myaw) * dx + math.cos(myaw) * dy
                    r, a = math.hypot(u, v), math.atan2(v, u)
                    if r < 1.0 or r > 45.0 or abs(a) > math.radians(55):
                        continue
                    seen.append((r, a, rcs))
                rng.shuffle(seen)
                for r, a, rcs in seen[:25]:
                    r += rng.gauss(0, 0.1)
                    a += rng.gauss(0, math.radians(0.3))
                    f.write(f"{t},{sensor},{r * math.cos(a):.2f},{r * math.sin(a):.2f},0,{rcs + rng.gauss(0, 1):.1f},"
                            f"{rng.gauss(0, 0.1):.2f},{rng.gauss(0, 0.1):.2f},1,3,0\n")


def nuscenes_mini():
    out = os.path.join(ROOT, "nuscenes_mini")
    tables = os.path.join(out, "v1.0-mini")
    os.makedirs(tables, exist_ok=True)
    real = os.path.join(ROOT, "nuscenes_radar")
    sources = {
        "RADAR_FRONT": "RADAR_FRONT/n008-2018-05-21-11-06-59-0400__RADAR_FRONT__1526915243042374.pcd",
        "RADAR_BACK_LEFT": "RADAR_BACK_LEFT/n015-2018-07-25-16-15-50+0800__RADAR_BACK_LEFT__1532506682462345.pcd",
        "RADAR_BACK_RIGHT": "RADAR_BACK_RIGHT/n008-2018-08-01-15-34-25-0400__RADAR_BACK_RIGHT__1533152711219287.pcd",
    }
    calib = {  # approximate nuScenes mounts: translation, yaw
        "RADAR_FRONT": ([3.412, 0.0, 0.5], 0.0),
        "RADAR_BACK_LEFT": ([-0.562, 0.628, 0.53], math.radians(174)),
        "RADAR_BACK_RIGHT": ([-0.562, -0.618, 0.53], math.radians(-176)),
    }
    def quat(yaw):
        return [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]
    log = [{"token": "log0", "logfile": "fixture", "vehicle": "n000", "date_captured": "2018-01-01", "location": "boston-seaport"}]
    scene, sample, ego_pose, sample_data = [], [], [], []
    sensor = [{"token": f"sensor_{c}", "channel": c, "modality": "radar"} for c in sources]
    calibrated = [{"token": f"calib_{c}", "sensor_token": f"sensor_{c}", "translation": calib[c][0],
                   "rotation": quat(calib[c][1]), "camera_intrinsic": []} for c in sources]
    # Two scenes: the same sweeps seen while driving straight, and while turning.
    for sc, (name, yaw_rate) in enumerate([("scene-fixture", 0.0), ("scene-fixture-turn", 0.4)]):
        t0 = 1500000000000000 + sc * 100000000
        scene.append({"token": f"scene{sc}", "log_token": "log0", "nbr_samples": 2,
                      "first_sample_token": f"sample{sc}_0", "last_sample_token": f"sample{sc}_1", "name": name,
                      "description": "three real sweeps, twice"})
        for k in range(2):
            sample.append({"token": f"sample{sc}_{k}", "timestamp": t0 + k * 500000,
                           "prev": f"sample{sc}_0" if k else "", "next": f"sample{sc}_1" if k == 0 else "",
                           "scene_token": f"scene{sc}"})
        for k in range(2):  # two key frames, 0.5 s apart, driving 4 m/s
            for i, c in enumerate(sources):
                t = t0 + k * 500000 + i * 15000
                token = f"sd{sc}_{c}_{k}"
                fname = f"samples/{c}/fixture{sc}__{c}__{t}.pcd"
                os.makedirs(os.path.join(out, "samples", c), exist_ok=True)
                shutil.copyfile(os.path.join(real, sources[c]), os.path.join(out, fname))
                dt = (t - t0) / 1e6
                ego_pose.append({"token": f"ego_{token}", "timestamp": t, "rotation": quat(yaw_rate * dt),
                                 "translation": [4.0 * dt, 0.0, 0.0]})
                sample_data.append({"token": token, "sample_token": f"sample{sc}_{k}", "ego_pose_token": f"ego_{token}",
                                    "calibrated_sensor_token": f"calib_{c}", "timestamp": t, "fileformat": "pcd",
                                    "is_key_frame": True, "height": 0, "width": 0, "filename": fname,
                                    "prev": f"sd{sc}_{c}_0" if k else "", "next": f"sd{sc}_{c}_1" if k == 0 else ""})
    for name, rows in [("log", log), ("scene", scene), ("sample", sample), ("sensor", sensor),
                       ("calibrated_sensor", calibrated), ("ego_pose", ego_pose), ("sample_data", sample_data)]:
        with open(os.path.join(tables, name + ".json"), "w") as f:
            json.dump(rows, f, indent=1)
    with open(os.path.join(out, "README.md"), "w") as f:
        f.write("# nuscenes_mini (test fixture)\n\nA nuScenes-layout dataroot of two scenes, made by "
                "`tools/make_fixtures.py`: its twelve radar sweeps are copies of the three real sweeps in "
                "`../nuscenes_radar` (nuScenes, Motional, CC BY-NC-SA 4.0; see the README there); the tables "
                "(poses, calibration, tokens) are made up. Only the tables `parmg map` reads are present.\n")


def sequence_umrr():
    out = os.path.join(ROOT, "sequence_umrr")
    os.makedirs(out, exist_ok=True)
    mounts = {"CORNER_LEFT": (3.5, 0.8, 0.5, math.radians(45)), "CORNER_RIGHT": (3.5, -0.8, 0.5, math.radians(-45))}
    with open(os.path.join(out, "sequence.yaml"), "w") as f:
        f.write("# Two UMRR-type corner radars (model umrr_ism) on a vehicle driving 3 s at 5 m/s: a wall 6 m to\n"
                "# the left, a parked car and a pole to the right, an overhead sign 5 m up across the road at x = 30.\n"
                "name: umrr\n"
                "sensors:\n")
        for name, (x, y, z, yaw) in mounts.items():
            f.write(f"  - {{name: {name}, translation: [{x}, {y}, {z}], "
                    f"rotation: [{math.cos(yaw / 2):.16f}, 0, 0, {math.sin(yaw / 2):.16f}], model: umrr_ism}}\n")
    with open(os.path.join(out, "ego_poses.csv"), "w") as f:
        f.write("timestamp_us,x,y,z,qw,qx,qy,qz\n")
        for k in range(0, 41):
            f.write(f"{k * 100000},{0.5 * k:.3f},0,0,1,0,0,0\n")
    # World points: (x, y, z, rcs in m²).
    world = [(x * 0.5, 6.0, 0.8, 5.0) for x in range(0, 100)]  # wall
    world += [(18.0 + dx, -4.0 + dy, 0.6, 10.0) for dx in (0.0, 2.0, 4.0) for dy in (0.0, -1.8)]  # parked car
    world += [(40.0, -5.0, 1.0, 3.0)]  # pole
    world += [(30.0, y * 1.0, 5.0, 20.0) for y in range(-5, 6)]  # overhead sign
    rng = random.Random(5)
    with open(os.path.join(out, "detections.csv"), "w") as f:
        f.write("timestamp_us,sensor,range_m,azimuth_deg,elevation_deg,radial_speed_mps,rcs_m2\n")
        for cycle in range(45):  # 15 Hz, 3 s
            for s, (sensor, (mx, my, mz, myaw)) in enumerate(sorted(mounts.items())):
                t = cycle * 66667 + s * 10000
                ego_x = 5.0 * t / 1e6
                sx, sy, sz = ego_x + mx, my, mz
                for (wx, wy, wz, rcs) in world:
                    dx, dy, dz = wx - sx, wy - sy, wz - sz
                    u = math.cos(myaw) * dx + math.sin(myaw) * dy
                    v = -math.sin(myaw) * dx + math.cos(myaw) * dy
                    horizontal = math.hypot(u, v)
                    r, az, el = math.sqrt(horizontal ** 2 + dz ** 2), math.atan2(v, u), math.atan2(dz, horizontal)
                    if r < 0.5 or r > 50.0 or abs(az) > math.radians(48) or rng.random() < 0.3:
                        continue
                    # Radial speed relative to the sensor moving at +5 m/s along x: d(range)/dt.
                    radial = -5.0 * dx / r
                    f.write(f"{t},{sensor},{r + rng.gauss(0, 0.1):.3f},{math.degrees(az) + rng.gauss(0, 0.3):.3f},"
                            f"{math.degrees(el) + rng.gauss(0, 0.5):.3f},{radial + rng.gauss(0, 0.05):.3f},"
                            f"{rcs * math.exp(rng.gauss(0, 0.3)):.3f}\n")


if __name__ == "__main__":
    sequence_street()
    sequence_umrr()
    nuscenes_mini()
