"""Speed of the camera model against OpenCV on the same points, one thread.

    python benchmarks/camera_projection.py [--points N] [--repeats R]

Prints median microseconds per call and the ratio against the OpenCV baseline run in the
same process: ground_to_pixel vs cv2.projectPoints, pixel_to_ground vs cv2.undistortPoints
(which does only the lens part of the work; the floor intersection is extra).
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from collections.abc import Callable

import cv2
import numpy as np

from floorpilot.geometry.camera import CameraModel


def median_us(fn: Callable[[], object], repeats: int) -> float:
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e6 * statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=64)
    parser.add_argument("--repeats", type=int, default=2000)
    args = parser.parse_args()
    cv2.setNumThreads(1)
    rng = np.random.default_rng(0)
    dist = (-0.28, 0.09, 0.001, -0.0005, -0.01)
    cam = CameraModel(640, 480, 560.0, 555.0, 322.3, 236.8, 0.37, math.radians(30), 0.2, dist)
    uv = rng.uniform([0, 0], [639, 479], (args.points, 2))
    xy = cam.pixel_to_ground(uv).xy_m
    obj = np.column_stack([xy, np.zeros(len(xy))])
    r_cw, t = cam.opencv_pose()
    rvec, _ = cv2.Rodrigues(r_cw)
    k, d = cam.camera_matrix, np.array(dist)
    uv_cv = uv.reshape(-1, 1, 2)

    rows = [
        (
            "ground_to_pixel",
            median_us(lambda: cam.ground_to_pixel(xy), args.repeats),
            "cv2.projectPoints",
            median_us(lambda: cv2.projectPoints(obj, rvec, t, k, d), args.repeats),
        ),
        (
            "pixel_to_ground",
            median_us(lambda: cam.pixel_to_ground(uv), args.repeats),
            "cv2.undistortPoints",
            median_us(lambda: cv2.undistortPoints(uv_cv, k, d), args.repeats),
        ),
    ]
    print(f"{args.points} points, distortion on, median of {args.repeats} calls, one thread")
    print(f"{'ours':<18}{'µs':>9}   {'baseline':<22}{'µs':>9}   ratio (ours/baseline)")
    for name, ours, base_name, base in rows:
        print(f"{name:<18}{ours:>9.1f}   {base_name:<22}{base:>9.1f}   {ours / base:>6.2f}")


if __name__ == "__main__":
    main()
