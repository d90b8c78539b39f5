"""Paper 002 (Baechler et al.), Sec. 5, at N = 6: mean RMSE of mds, emds, cemds and cdm.

    .venv/bin/python scripts/study_baechler.py [--trials 1000] [--seed 0] [--json OUT]

Protocol (Sec. 5): N = 6 points uniform in the unit square, every pair measured, Gaussian
noise of standard deviation sigma_d on each distance and sigma_alpha on each directed angle
(one direction per pair), 1000 trials per cell on the grid sigma_d in {0.01, 0.06, 0.17},
sigma_alpha in {0.108, 0.5} rad (6.2 and 28.6 degrees).  Point sets are shared across cells
(trial t uses the same points in every cell), noise is seeded per (trial, cell).

The methods get the raw noisy distances (``distances=``), as in the paper.  A problem file
only holds ranges ``value +- 3 sigma`` clipped at 0, whose midpoint moves when the value is
within 3 sigma of 0; the ``cdm/midpoint`` row shows what that costs.  Variant rows:
``emds/star`` recovers the points from the edges at one node only (the original E-MDS
recovery), ``cemds/left`` projects onto C from the left only (eq. 11 as printed).

RMSE is sqrt(mean_i ||x_i - truth_i||^2) after the alignment each method's information allows
(rigid with reflection for mds, translation for the direction methods).  Times are the mean
wall time of one method call.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from locsolve import generate
from locsolve.evaluate import rmse
from locsolve.methods import METHODS

SIGMA_D = (0.01, 0.06, 0.17)
SIGMA_ALPHA = (0.108, 0.5)

#: (row label, method, options, use raw distances)
ROWS = [
    ("mds", "mds", {}, True),
    ("emds", "emds", {}, True),
    ("cemds", "cemds", {}, True),
    ("cdm", "cdm", {}, True),
    ("emds/star", "emds", {"recover": "star"}, True),
    ("cemds/left", "cemds", {"projection": "left", "max_iterations": 1000, "tolerance": 1e-10}, True),
    ("cdm/midpoint", "cdm", {}, False),
]


def run_cell(sigma_d: float, sigma_alpha: float, cell: tuple[int, int], trials: int, seed: int, rows) -> dict:
    errors = {label: np.empty(trials) for label, *_ in rows}
    seconds = {label: 0.0 for label, *_ in rows}
    gap = 0.0
    cemds_iterations = []
    left_iterations = []
    left_unconverged = 0
    for trial in range(trials):
        scenario = generate.network(6, 2, directions=True, seed=seed * 1_000_003 + trial)
        rng = np.random.default_rng([seed, trial, *cell])
        draw = generate.draw(scenario, noise_distance=sigma_d, noise_angle=sigma_alpha, rng=rng)
        coordinates = {}
        for label, name, options, raw in rows:
            kwargs = dict(options)
            if raw:
                kwargs["distances"] = draw.distances
            start = time.perf_counter()
            result = METHODS[name].estimate(draw.problem, rng=rng, **kwargs)
            seconds[label] += time.perf_counter() - start
            if result.status != "ok":
                raise RuntimeError(f"{label}: {result.status}: {result.reason}")
            coordinates[label] = result.coordinates[0]
            errors[label][trial] = rmse(result.coordinates, scenario.truth, result.frame)
            if label == "cemds":
                cemds_iterations.append(result.info["iterations"])
            if label == "cemds/left":
                left_iterations.append(result.info["iterations"])
                left_unconverged += not result.info["converged"]
        if "cemds" in coordinates and "cdm" in coordinates:
            gap = max(gap, float(np.abs(coordinates["cemds"] - coordinates["cdm"]).max()))
    methods = {
        label: {
            "rmse_mean": float(errors[label].mean()),
            "rmse_sem": float(errors[label].std(ddof=1) / np.sqrt(trials)) if trials > 1 else None,
            "us_per_call": seconds[label] / trials * 1e6,
        }
        for label in errors
    }
    if "cdm" in errors:
        for label in errors:
            diff = errors[label] - errors["cdm"]
            methods[label]["minus_cdm_mean"] = float(diff.mean())
            methods[label]["minus_cdm_sem"] = (float(diff.std(ddof=1) / np.sqrt(trials)) if trials > 1
                                               else None)
    out = {
        "sigma_d": sigma_d,
        "sigma_alpha": sigma_alpha,
        "trials": trials,
        "methods": methods,
        "cemds_minus_cdm_max_abs": gap,
    }
    if cemds_iterations:
        out["cemds_iterations_max"] = int(max(cemds_iterations))
    if left_iterations:
        out["cemds_left_iterations_median"] = float(np.median(left_iterations))
        out["cemds_left_unconverged"] = left_unconverged
    if "cemds" in errors and "cdm" in errors:
        out["cdm_better_fraction"] = float(np.mean(errors["cdm"] < errors["cemds"] - 1e-12))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--trials", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-variants", action="store_true", help="only mds, emds, cemds, cdm")
    parser.add_argument("--json", help="write the table here")
    args = parser.parse_args()
    rows = ROWS[:4] if args.no_variants else ROWS
    start = time.perf_counter()
    cells = []
    for i, sigma_d in enumerate(SIGMA_D):
        for j, sigma_alpha in enumerate(SIGMA_ALPHA):
            cells.append(run_cell(sigma_d, sigma_alpha, (i, j), args.trials, args.seed, rows))
    elapsed = time.perf_counter() - start

    labels = [label for label, *_ in rows]
    print(f"paper 002 Sec. 5, N = 6, {args.trials} trials per cell, seed {args.seed}: mean RMSE")
    print(f"{'sigma_d':>7} {'sigma_a':>7} " + " ".join(f"{label:>12}" for label in labels)
          + "  cemds-cdm")
    for cell in cells:
        values = " ".join(f"{cell['methods'][label]['rmse_mean']:>12.5f}" for label in labels)
        print(f"{cell['sigma_d']:>7} {cell['sigma_alpha']:>7} {values}  "
              f"{cell['cemds_minus_cdm_max_abs']:.1e}")
    if "cdm" in labels:
        print("paired difference to cdm, mean (standard error) x 1e-4:")
        for cell in cells:
            print(f"{cell['sigma_d']:>7} {cell['sigma_alpha']:>7} " + " ".join(
                f"{cell['methods'][label]['minus_cdm_mean'] * 1e4:>7.1f}"
                f"({(cell['methods'][label]['minus_cdm_sem'] or 0) * 1e4:>4.1f})"
                for label in labels
            ))
    print("standard error of the mean, largest over cells: " + ", ".join(
        f"{label} {max(c['methods'][label]['rmse_sem'] or 0.0 for c in cells):.5f}" for label in labels
    ))
    print("mean microseconds per call: " + ", ".join(
        f"{label} {np.mean([c['methods'][label]['us_per_call'] for c in cells]):.0f}" for label in labels
    ))
    if "cemds_iterations_max" in cells[0]:
        print(f"cemds iterations, largest: {max(c['cemds_iterations_max'] for c in cells)}")
    if "cemds_left_iterations_median" in cells[0]:
        print("cemds/left iterations, median per cell: " + ", ".join(
            f"{c['cemds_left_iterations_median']:.0f}" for c in cells
        ) + f"; unconverged: {sum(c['cemds_left_unconverged'] for c in cells)}")
    print(f"total {elapsed:.1f} s")
    if args.json:
        with open(args.json, "w") as out:
            json.dump(
                {"paper": "002", "nodes": 6, "trials": args.trials, "seed": args.seed, "seconds": elapsed,
                 "cells": cells},
                out,
                indent=2,
            )


if __name__ == "__main__":
    main()
