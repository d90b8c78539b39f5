"""Timings of the best estimate and of the uncertainty enclosure (issue 23, items 2 and 3).

Random anchored networks in the unit square (cube): ``n`` points, the pairs within a radius
that keeps about 12 (2-D) or 16 (3-D) neighbours a point measured, ranges ``d +- 3 sigma``
(sigma 0.01, noise truncated at 3 sigma so the truth meets every range), ``dim + 2`` exact
anchors at their truth, folded; the box is the ranges smoothed (``bounds.smoothing``).  Two
starts: a configuration of the box near the truth (the truth moved by 2 sigma, pulled into the
box by ``embed.pull``: what a solution's coordinates are like) and a poor one (the box's
embedding, ``embed.embed_box``).  Printed per size: for each start the estimate's time, LM
steps and cost over the estimate from the truth, its median error against the start's; the
enclosure's time and median radius; the sampled (inner) radius's time and median (32
samples, n <= 300).

    .venv/bin/python scripts/bench_estimate.py [--sizes 50 200 1000] [--dim 2 3]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from locsolve.anchors import fold, reach
from locsolve.bounds.smoothing import smooth
from locsolve.embed import embed_box, pull, squared_distances
from locsolve.estimate import best_estimate
from locsolve.problem import Problem
from locsolve.sampling import sampled_radius
from locsolve.uncertainty import enclosure, radius


def network(n: int, dim: int, seed: int, sigma: float = 0.01, degree: float | None = None):
    """A random anchored network of any size (``generate.network`` stops at 200 points)."""
    rng = np.random.default_rng(seed)
    truth = rng.random((n, dim))
    degree = (12 if dim == 2 else 16) if degree is None else degree
    ball = math.pi if dim == 2 else 4 * math.pi / 3
    r = (degree / (n * ball)) ** (1 / dim)
    s = squared_distances(truth)
    measured = (s <= r * r) & ~np.eye(n, dtype=bool)
    d = np.sqrt(s)
    noise = rng.standard_normal((n, n))
    while (bad := np.abs(noise) > 3).any():  # truncated at 3 sigma
        noise[bad] = rng.standard_normal(int(bad.sum()))
    noise = np.triu(noise, 1)
    read = d + sigma * (noise + noise.T)
    unknown = math.sqrt(dim)
    lower = np.where(measured, np.maximum(np.minimum(read - 3 * sigma, d), 0.0) ** 2, 0.0)
    upper = np.where(measured, np.maximum(read + 3 * sigma, d) ** 2, unknown ** 2)
    lower, upper = np.minimum(lower, s), np.maximum(upper, s)  # rounding: the truth inside
    lower = np.where(measured, lower, 0.0)
    upper = np.where(measured, upper, unknown ** 2)
    np.fill_diagonal(upper, 0.0)
    p = Problem(labels=tuple(f"P{i + 1}" for i in range(n)), dimension=dim, lower=lower,
                upper=upper, measured=measured, unknown_max=unknown, truth=truth,
                anchors={i: truth[i].copy() for i in range(dim + 2)})
    return fold(p)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="*", default=[50, 200, 1000])
    ap.add_argument("--dim", type=int, nargs="*", default=[2, 3])
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    print(f"{'dim':>3} {'n':>5} {'pairs':>6} | near start: {'time':>6} {'steps':>5} "
          f"{'cost/ref':>8} {'err':>7} {'start':>7} | poor start: {'time':>6} {'steps':>5} "
          f"{'cost/ref':>8} {'err':>7} {'start':>7} | {'enclose':>7} {'radius':>6} | "
          f"{'sampled':>7} {'radius':>6}")
    for dim in args.dim:
        for n in args.sizes:
            p = network(n, dim, args.seed)
            lower, upper, _ = smooth(p.lower, p.upper)
            rng = np.random.default_rng(args.seed)
            near = pull(p.truth + rng.normal(scale=0.02 / math.sqrt(dim), size=p.truth.shape),
                        lower, upper)
            for i, x in p.anchors.items():
                near[i] = x
            poor, _ = embed_box(lower, upper, dim, input_lower=lower, input_upper=upper,
                                anchors=p.anchors)
            ref = best_estimate(p, [p.truth], lower, upper)
            cells = []
            for start in (near, poor):
                t = time.perf_counter()
                est = best_estimate(p, [start], lower, upper)
                seconds = time.perf_counter() - t
                err = np.median(np.linalg.norm(est.coordinates - p.truth, axis=1))
                err0 = np.median(np.linalg.norm(start - p.truth, axis=1))
                cells.append(f"{seconds:17.2f}s {est.iterations:>5} {est.cost / ref.cost:8.4f} "
                             f"{err:7.4f} {err0:7.4f}")
                if start is near:
                    first = est
            fixed = {i: (x, reach(p, i)) for i, x in p.anchors.items()}
            t = time.perf_counter()
            Xlo, Xhi = enclosure(lower, upper, dim, fixed)
            t_enc = time.perf_counter() - t
            r = np.median(radius(Xlo, Xhi, first.coordinates))
            t_s = r_s = float("nan")
            if n <= 300:
                t = time.perf_counter()
                inner = sampled_radius(p, lower, upper, first.coordinates,
                                       np.random.default_rng(0))
                t_s = time.perf_counter() - t
                r_s = np.median(inner)
            pairs = int(np.triu(p.measured, 1).sum())
            print(f"{dim:>3} {n:>5} {pairs:>6} |{cells[0]} |{cells[1]} | {t_enc:6.2f}s "
                  f"{r:6.3f} | {t_s:6.2f}s {r_s:6.3f}", flush=True)


if __name__ == "__main__":
    main()
