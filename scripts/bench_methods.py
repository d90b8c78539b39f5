"""Median wall time per call of each baseline at N = 6 (issue 4: a few hundred microseconds).

    .venv/bin/python scripts/bench_methods.py [--nodes 6] [--dim 2] [--calls 2000] [--json OUT]

Problems: a complete graph in the unit square with distance noise 0.06 and angle noise 0.108
(paper 002's middle cell); directions for mds/emds/cemds/cdm, bearings for orient.  Each
call is timed alone with perf_counter after a warm-up; the median is reported in microseconds.
"""

from __future__ import annotations

import argparse
import json
import platform
import time

import numpy as np

from locsolve import generate
from locsolve.methods import METHODS


def bench(name: str, problem, calls: int, **options) -> dict:
    method = METHODS[name].estimate
    rng = np.random.default_rng(0)
    for _ in range(20):
        result = method(problem, rng=rng, **options)
    assert result.status == "ok", (name, result.reason)
    times = np.empty(calls)
    for t in range(calls):
        start = time.perf_counter()
        method(problem, rng=rng, **options)
        times[t] = time.perf_counter() - start
    return {
        "method": name,
        "options": options,
        "median_us": float(np.median(times) * 1e6),
        "p90_us": float(np.quantile(times, 0.9) * 1e6),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--nodes", type=int, default=6)
    parser.add_argument("--dim", type=int, default=2)
    parser.add_argument("--calls", type=int, default=2000)
    parser.add_argument("--json", help="write the figures here")
    args = parser.parse_args()
    common = dict(noise_distance=0.06, noise_angle=0.108, seed=1)
    with_directions = generate.network(args.nodes, args.dim, directions=True, **common)
    cases = [
        ("mds", with_directions, {}),
        ("mds", with_directions, {"sample": "random"}),
        ("emds", with_directions, {}),
        ("cemds", with_directions, {}),
        ("cdm", with_directions, {}),
    ]
    if args.dim == 2:
        with_bearings = generate.network(args.nodes, 2, bearings=True, **common)
        cases += [("orient", with_bearings, {}), ("cdm", with_bearings, {})]
    rows = []
    print(f"N = {args.nodes}, {args.dim}-D, {args.calls} calls each, numpy {np.__version__}, "
          f"{platform.processor() or platform.machine()}")
    print(f"{'method':<8} {'options / input':<22} {'median us':>10} {'p90 us':>8}")
    for name, problem, options in cases:
        row = bench(name, problem, args.calls, **options)
        row["input"] = "bearings" if problem.bearings else "directions"
        rows.append(row)
        label = ",".join(f"{k}={v}" for k, v in options.items()) or row["input"]
        print(f"{name:<8} {label:<22} {row['median_us']:>10.1f} {row['p90_us']:>8.1f}")
    if args.json:
        with open(args.json, "w") as out:
            json.dump({"nodes": args.nodes, "dim": args.dim, "calls": args.calls, "rows": rows}, out,
                      indent=2)


if __name__ == "__main__":
    main()
