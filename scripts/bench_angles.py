"""Bearings in the search (issue 27): campaigns with range and bearing (`generate.campaign`,
`bearings=True`: each pose a random heading, a bearing of everything it ranges, sigma 0.005
rad; ranges sigma 0.15 m) solved with the bearings and with the ranges alone.  Per scenario:
status, solutions, seconds, the estimate's RMSE, the poses' radii (median, largest), the
ratio of each pose's radius with bearings to its radius without (median, largest, and the
share of poses at most 0.5), and whether the truth lies within every radius.

    .venv/bin/python scripts/bench_angles.py                  # seeds 0-4, 2 robots x 10 poses
    .venv/bin/python scripts/bench_angles.py --robots 4 --poses 20 --seeds 3

The seconds are of the solve call alone (``time.perf_counter``); time whole commands with
farm-bench.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np

import locsolve
from locsolve import generate


def rmse(X, T) -> float:
    return float(np.sqrt(((X - T) ** 2).sum(axis=1).mean()))


def run(problem, poses):
    t0 = time.perf_counter()
    r = locsolve.solve(problem, time_limit=300)
    seconds = time.perf_counter() - t0
    T = np.asarray(problem.truth)
    if not r.solutions:
        return r, seconds, None, None, False
    s = r.solutions[0]
    E = s.coordinates if s.estimate is None else s.estimate
    radius = None if s.radius is None else np.asarray(s.radius)[poses]
    inside = radius is not None and bool(
        (np.linalg.norm(E - T, axis=1)[poses] <= radius + 1e-9).all())
    return r, seconds, rmse(E[poses], T[poses]), radius, inside


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--robots", type=int, default=2)
    ap.add_argument("--poses", type=int, default=10)
    ap.add_argument("--landmarks", type=int, default=12)
    ap.add_argument("--sigma", type=float, default=0.15, help="range sigma (m)")
    ap.add_argument("--bearing-sigma", type=float, default=0.005)
    args = ap.parse_args()
    print(f"{'seed':>4} {'pts':>4} {'with':>5} {'status':>9} {'sols':>4} {'s':>7} {'rmse':>6} "
          f"{'r med':>6} {'r max':>6} {'in':>3} {'ratio med':>9} {'ratio max':>9} "
          f"{'<=0.5':>6}")
    for seed in range(args.seeds):
        p = generate.campaign(robots=args.robots, poses=args.poses, landmarks=args.landmarks,
                              sigma_min=args.sigma, sigma_max=args.sigma, bearings=True,
                              bearing_sigma=args.bearing_sigma, seed=seed)
        poses = np.array(sorted(set(range(p.n)) - set(p.anchors)))
        plain = run(replace(p, bearings=()), poses)
        both = run(p, poses)
        for name, (r, seconds, err, radius, inside) in (("no", plain), ("yes", both)):
            line = (f"{seed:>4} {p.n:>4} {name:>5} {r.status.value:>9} {len(r.solutions):>4} "
                    f"{seconds:>7.2f} ")
            if radius is None:
                print(line + "-")
                continue
            line += (f"{err:>6.3f} {np.median(radius):>6.3f} {radius.max():>6.3f} "
                     f"{'y' if inside else 'n':>3}")
            if name == "yes" and plain[3] is not None:
                ratio = radius / plain[3]
                line += (f" {np.median(ratio):>9.3f} {ratio.max():>9.3f} "
                         f"{(ratio <= 0.5).mean():>6.0%}")
            print(line)


if __name__ == "__main__":
    main()
