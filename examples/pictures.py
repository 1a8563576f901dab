"""Pictures of the PRRR arm and its workspace, and of the PUMA 560 as a stick figure.

Writes PNG and SVG files into ./out (or the folder given with --out):

    prrr.png                 the arm at its "home" pose, from its design geometry
    prrr_pose.png            the arm at a more interesting pose
    prrr_frames.png          the home pose, semi-transparent, with the modified-DH frames 0..4 and P
    prrr_pose_frames.png     the same at the interesting pose
    prrr_workspace.png       the reachable workspace: point cloud, x-z and x-y sections with outlines
    prrr_manipulability.png  max manipulability per cell over (radius, height), near-singular samples
    puma560.png              the PUMA 560 (no shapes in its model: drawn as sticks) with its DH frames

Run:

    .venv/bin/python examples/pictures.py                  # full sample counts (about 20 s)
    .venv/bin/python examples/pictures.py --samples 20000  # quicker, coarser workspace pictures

The sample count can also come from the environment variable ARMLAB_PICTURE_SAMPLES.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only, no window

import numpy as np  # noqa: E402

import armlab  # noqa: E402
from armlab import (
    viz,  # noqa: E402
    workspace,  # noqa: E402
)

#: A pose that shows every joint at work: d1 (m), theta2, theta3, theta4 (rad).
PRRR_POSE = np.array([0.45, 0.6, -1.1, 0.8])


def main(argv: list[str] | None = None) -> list[Path]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out", help="output folder (default: ./out)")
    parser.add_argument(
        "--samples",
        type=int,
        default=int(os.environ.get("ARMLAB_PICTURE_SAMPLES", "200000")),
        help="joint samples for the workspace and manipulability pictures (default 200000)",
    )
    parser.add_argument("--seed", type=int, default=0, help="random seed of the samples")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []

    def both(stem: str) -> list[Path]:
        return [out / f"{stem}.png", out / f"{stem}.svg"]

    t0 = time.perf_counter()
    prrr = armlab.load("prrr")
    home = prrr.pose("home")
    written += viz.save_robot_figure(prrr, home, both("prrr"))
    written += viz.save_robot_figure(prrr, PRRR_POSE, both("prrr_pose"), view=(24.0, -50.0))
    frames = dict(frames=True, frame_scale=0.2, alpha=0.4)
    written += viz.save_robot_figure(prrr, home, both("prrr_frames"), **frames)
    written += viz.save_robot_figure(
        prrr, PRRR_POSE, both("prrr_pose_frames"), view=(24.0, -50.0), **frames
    )

    n = args.samples
    ws = workspace.sample_workspace(prrr, n, seed=args.seed)
    viz.plot_workspace(
        prrr,
        ws,
        section_count=max(n // 10, 2000),
        seed=args.seed,
        q=home,
        path=both("prrr_workspace"),
    )
    written += both("prrr_workspace")
    singular = workspace.singular_configurations(prrr, ws.q, threshold=0.02)
    mmap = workspace.manipulability_map(prrr, "rz", samples=ws, cell=0.025)
    viz.plot_manipulability_map(
        prrr, mmap, singular=singular, q=home, path=both("prrr_manipulability")
    )
    written += both("prrr_manipulability")

    puma = armlab.load("puma560")
    written += viz.save_robot_figure(
        puma, puma.pose("nominal"), both("puma560"), frames=True, frame_scale=0.08
    )
    for p in written:
        print(p)
    print(f"{len(written)} files in {time.perf_counter() - t0:.1f} s")
    return written


if __name__ == "__main__":
    main()
