#!/usr/bin/env python
"""What factor the local solution test needs (bnp/local.py, option local_factor).

    python scripts/study_local.py [--seeds 6] [--sizes 2:30,2:50,3:15,3:20,3:30]
                                  [--time-limit 30] [--starts 24] [--json study-local.json]

For generated networks (points uniform in the unit square/cube, about 10 neighbours in 2-D and
12 in 3-D, ranges value +- 3 sigma with sigma = 1e-3; connected and generically rigid), each
solved with the default options and its search tree saved, every non-empty box the search
ended on or split is examined:

- a configuration meeting the box's ranges is searched from ``--starts`` seeded random points
  of the box (each embedded, fitted to its measured pairs and pulled into the box);
- the configurations found are grouped: two are apart when, aligned (Kabsch, reflections
  allowed), some point differs by more than 20 times the widest measured range in distance;
- the box's *factor* is the largest ratio, over the pairs wider than their solution width, of
  its range to the first-order width at the first configuration found.

A box holding one group is one solution at its factor; a box holding two or more holds distinct
configurations, and a local_factor at or above its factor would merge them.  Prints, per case,
the largest factor of the one-group boxes and the smallest of the two-group boxes, and writes
every box's row as JSON.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from locsolve._threads import single_blas_thread

single_blas_thread()  # as the command line does (before numpy is imported)

import numpy as np  # noqa: E402

from locsolve.bnp import solve  # noqa: E402
from locsolve.bnp.local import first_order_widths  # noqa: E402
from locsolve.bnp.prepare import prepare  # noqa: E402
from locsolve.embed import cholesky_embed, kabsch, pull, refine, squared_distances  # noqa: E402
from locsolve.generate import network  # noqa: E402
from locsolve.graph import is_connected, rigidity  # noqa: E402
from locsolve.options import Options  # noqa: E402


def make(q: int, n: int, seed: int):
    degree = 10.0 if q == 2 else 12.0
    if q == 2:
        radius = 1.15 * math.sqrt(degree / ((n - 1) * math.pi))
    else:
        radius = 1.2 * (degree / ((n - 1) * 4.0 / 3.0 * math.pi)) ** (1.0 / 3.0)
    for s in range(seed * 100, seed * 100 + 100):
        p = network(n, q, radius=min(radius, 1.5), noise_distance=1e-3, seed=s)
        if is_connected(p.measured) and rigidity(p.measured, q).rigid:
            return p, s
    raise RuntimeError("no network")


def configurations(lower, upper, q, measured, starts, rng):
    """Configurations inside the box from seeded random points of it."""
    iu = np.triu_indices(len(lower), 1)
    found = []
    for _ in range(starts):
        t = lower + rng.random(lower.shape) * (upper - lower)
        t = np.triu(t, 1)
        t = t + t.T
        X, _ = cholesky_embed(t, q)
        X = refine(X, t, measured.astype(float))
        X = pull(X, lower, upper, margin=0.1, iterations=100)
        s = squared_distances(X)[iu]
        if ((s >= lower[iu]) & (s <= upper[iu])).all():
            found.append(X)
    return found


def groups(found, apart):
    reps = []
    for X in found:
        for Y in reps:
            R, t = kabsch(X, Y)
            if np.linalg.norm(X @ R + t - Y, axis=1).max() <= apart:
                break
        else:
            reps.append(X)
    return len(reps)


def study(q, n, seed, time_limit, starts):
    p, s = make(q, n, seed)
    setup = prepare(p, Options.from_problem(p))
    r = solve(p, time_limit=time_limit, save_tree=True)
    data = np.where(p.measured, p.upper - p.lower, 0.0)
    widths = setup.widths * setup.scale
    widest = float((np.sqrt(p.upper) - np.sqrt(p.lower))[p.measured].max())
    rng = np.random.default_rng(seed)
    iu = np.triu_indices(n, 1)
    rows = []
    for node in r.tree:
        if node.kind not in ("solution", "internal"):
            continue
        lo, hi = node.lower, node.upper
        w = widths[iu] if isinstance(widths, np.ndarray) else widths
        ext = (hi - lo)[iu]
        if (ext <= w).all():
            continue  # within its widths: the local test was never asked
        found = configurations(lo, hi, q, p.measured, starts, rng)
        if not found:
            rows.append({"kind": node.kind, "depth": node.depth, "groups": 0})
            continue
        W = first_order_widths(found[0], p.measured, data)
        wide = ext > w
        factor = float((ext[wide] / W[iu][wide]).max()) if W is not None else math.inf
        rows.append({"kind": node.kind, "depth": node.depth, "factor": factor,
                     "groups": groups(found, 20.0 * widest)})
    return {"dim": q, "n": n, "seed": s, "status": str(r.status), "solutions": len(r.solutions),
            "boxes": r.stats.boxes_total, "local": r.stats.boxes_local, "rows": rows}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=6)
    ap.add_argument("--sizes", default="2:30,2:50,3:15,3:20,3:30")
    ap.add_argument("--time-limit", type=float, default=30.0)
    ap.add_argument("--starts", type=int, default=24)
    ap.add_argument("--json", type=Path, default=Path("study-local.json"))
    args = ap.parse_args()
    out = []
    for item in args.sizes.split(","):
        q, n = (int(v) for v in item.split(":"))
        for seed in range(args.seeds):
            c = study(q, n, seed, args.time_limit, args.starts)
            one = [x["factor"] for x in c["rows"] if x["groups"] == 1]
            two = [x["factor"] for x in c["rows"] if x["groups"] >= 2]
            print(f"{q}-D {n:3d} seed {c['seed']:4d}: {c['status']:10s} {c['solutions']:2d} sol "
                  f"{c['boxes']:5d} boxes ({c['local']} local); one configuration: "
                  f"{len(one)} boxes, factor max {max(one, default=float('nan')):.2f}; "
                  f"two or more: {len(two)} boxes, factor min "
                  f"{min(two, default=float('nan')):.2f}", flush=True)
            out.append(c)
    args.json.write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
