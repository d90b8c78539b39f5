"""Campaign-like scenarios (issue 23): a room, landmarks as anchors, robots at poses, ranges
+-3 sigma with sigma 0.05-0.2 m.  Per scenario: the solve's status, solutions, seconds, the
estimate's and mds's RMSE to the truth, and each point's radius (median and largest).

    .venv/bin/python scripts/bench_campaign.py            # 2-D and 3-D, seeds 0-4
    .venv/bin/python scripts/bench_campaign.py --dim 2 --seeds 10 --outliers 0.02

Time the whole command from outside with a process timer, e.g. ``/usr/bin/time -v locsolve
solve campaign.yaml``; this script times the solve call alone (``time.perf_counter``).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import locsolve
from locsolve import generate
from locsolve.embed import kabsch
from locsolve.methods import run


def rmse(X, T) -> float:
    return float(np.sqrt(((X - T) ** 2).sum(axis=1).mean()))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dim", type=int, choices=(2, 3), action="append")
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--robots", type=int, default=4)
    ap.add_argument("--poses", type=int, default=20)
    ap.add_argument("--outliers", type=float, default=0.0)
    args = ap.parse_args()
    print(f"{'dim':>3} {'seed':>4} {'points':>6} {'status':>10} {'sols':>4} {'seconds':>8} "
          f"{'rmse est':>8} {'rmse mds':>8} {'radius med':>10} {'radius max':>10}")
    for dim in args.dim or (2, 3):
        for seed in range(args.seeds):
            p = generate.campaign(dim=dim, robots=args.robots, poses=args.poses,
                                  outliers=args.outliers, seed=seed)
            t0 = time.perf_counter()
            r = locsolve.solve(p, time_limit=120)
            seconds = time.perf_counter() - t0
            T = np.asarray(p.truth)
            est = med = top = float("nan")
            if r.solutions:
                s = min(r.solutions, key=lambda s: rmse(
                    s.coordinates if s.estimate is None else s.estimate, T))
                E = s.coordinates if s.estimate is None else s.estimate
                est = rmse(E, T)
                if s.radius is not None:
                    med, top = float(np.median(s.radius)), float(np.max(s.radius))
            Y = run("mds", p).coordinates[0]
            R, t = kabsch(Y, T)
            print(f"{dim:>3} {seed:>4} {p.n:>6} {r.status:>10} {len(r.solutions):>4} "
                  f"{seconds:>8.2f} {est:>8.3f} {rmse(Y @ R + t, T):>8.3f} {med:>10.3f} "
                  f"{top:>10.3f}")


if __name__ == "__main__":
    main()
