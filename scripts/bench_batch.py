"""Batches of small problems: a UWB-like campaign of one tag among 8 anchors, solved snapshot by
snapshot.  Each snapshot is a 9-point 2-D problem (the 8 anchors at known places around a 10 x 8 m
room, the tag's 8 ranges with sigma 0.1 m, each range its read +- 3 sigma, truncated noise),
solved as one box.

Measures (a) ``locsolve.solve`` per snapshot in this process (median ms, snapshots a second),
(b) the batch command of the README (``locsolve solve DIR -o OUT --jobs J``) over the snapshot
files written to a temporary folder, timed as a whole process, (c) a profile (cProfile) of
where a snapshot's time goes, and prints a table.  Beside it the tag's error against the truth
for the estimate and for a plain least-squares trilateration (the accuracy both reach).

    .venv/bin/python scripts/bench_batch.py                     # everything, 200 snapshots
    .venv/bin/python scripts/bench_batch.py --no-batch --top 25 # in-process and profile only
    .venv/bin/python scripts/bench_batch.py --save ref.json     # the answers, for --check
    .venv/bin/python scripts/bench_batch.py --check ref.json    # the same answers, bit for bit?

``--save`` writes every snapshot's answer (status, solution count, box counts, certificate,
coordinates, estimate, radii, ...; floats as ``float.hex``) from the in-process solves;
``--check`` compares both the in-process answers and those read back from the batch command's
result files against it and exits 1 on any difference.  Times are wall (``time.perf_counter``)
and CPU (``time.process_time``; the batch command's user + system time from ``getrusage``):
on a shared machine the CPU figure moves less.  For figures to quote, time the command from
outside with a process timer over several runs (``/usr/bin/time -v locsolve solve DIR -o OUT
--jobs 1 -q``).
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import math
import os
import pstats
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import locsolve
from locsolve.anchors import fold
from locsolve.campaign import robot_walk
from locsolve.io import load_problem, write_problem
from locsolve.noise import RANGE_SIGMAS, _measure
from locsolve.problem import Problem

#: the room (metres) and the anchors at fixed, known places around it: corners and mid-walls
ROOM = (10.0, 8.0)
ANCHORS = np.array([[0.0, 0.0], [5.0, 0.0], [10.0, 0.0], [10.0, 4.0],
                    [10.0, 8.0], [5.0, 8.0], [0.0, 8.0], [0.0, 4.0]])
SIGMA = 0.1
#: the tag's steps between snapshots (metres)
STEP = 0.3
#: the stages a snapshot's time is reported by in the profile (function names, cumulative)
STAGES = (("prepare", "prepare.py", "prepare"), ("search", "search.py", "search"),
          ("finish", "finish.py", "finish"), ("estimate", "finish.py", "_estimate"),
          ("certificate", "finish.py", "_certificate"),
          ("enclosure", "uncertainty.py", "enclosure"),
          ("sampled radius", "sampling.py", "sampled_radius"),
          ("uncertainty (both)", "finish.py", "_uncertain"))


def snapshot(tag: np.ndarray, rng: np.random.Generator, number: int) -> Problem:
    """One snapshot: the anchors and the tag, the tag's 8 ranges (read +- 3 sigma)."""
    pts = np.vstack([ANCHORS, tag[None, :]])
    n, t = len(pts), len(ANCHORS)
    i, k = np.arange(t), np.full(t, t)
    true_s = ((pts[i] - pts[k]) ** 2).sum(axis=1)
    sd = np.full(t, SIGMA)
    reads, low, high, _ = _measure(true_s, sd, rng, noise="truncated", nonnegative=True,
                                   outliers=0.0, outlier_scale=None,
                                   span=math.hypot(*ROOM))
    lower, upper = np.zeros((n, n)), np.zeros((n, n))
    sigma = np.full((n, n), np.nan)
    measured = np.zeros((n, n), dtype=bool)
    lower[i, k] = lower[k, i] = low
    upper[i, k] = upper[k, i] = high
    sigma[i, k] = sigma[k, i] = sd
    measured[i, k] = measured[k, i] = True
    # unknown_max as locsolve convert sets it: the sum of the measured upper distances
    unknown_max = float(sum(float(d) + RANGE_SIGMAS * SIGMA for d in reads))
    upper[~measured & ~np.eye(n, dtype=bool)] = unknown_max * unknown_max
    labels = tuple(f"A{j + 1}" for j in range(t)) + ("T",)
    p = Problem(labels=labels, dimension=2, lower=lower, upper=upper, measured=measured,
                unknown_max=unknown_max, name=f"uwb-{number:03d}",
                description="UWB-like snapshot: one tag ranging 8 anchors, sigma 0.1 m",
                anchors={j: ANCHORS[j].copy() for j in range(t)}, sigma=sigma,
                sigma_factor=RANGE_SIGMAS, truth=pts)
    return fold(p)


def campaign(count: int, seed: int) -> list[Problem]:
    """``count`` snapshots of the tag's smooth random walk, seeded."""
    rng = np.random.default_rng(seed)
    walk = robot_walk(ROOM, count, STEP, rng)
    return [snapshot(x, rng, j) for j, x in enumerate(walk)]


def write_files(problems: list[Problem], folder: Path) -> list[Problem]:
    """The snapshots as problem files in ``folder``, and the problems read back from them
    (what the batch command solves; the in-process solves take the same)."""
    out = []
    for p in problems:
        path = folder / f"{p.name}.yaml"
        write_problem(p, path)
        out.append(load_problem(path))
    return out


def _hex(a) -> object:
    """Floats as ``float.hex`` (bitwise), nested lists for arrays; None stays None."""
    if a is None:
        return None
    arr = np.asarray(a, dtype=np.float64)
    if arr.ndim == 0:
        return float(arr).hex()
    return [_hex(x) for x in arr]


def answer(r) -> dict:
    """What must not change: a snapshot's status, counts, certificate, coordinates, estimate,
    radii (floats bitwise)."""
    st = r.stats
    return {
        "status": str(r.status),
        "solutions": len(r.solutions),
        "stats": {k: int(getattr(st, k)) for k in st.COUNTS},
        "tolerance": _hex(r.tolerance),
        "solution": [{
            "boxes": s.boxes, "certified": s.certified, "certified_reason": s.certified_reason,
            "certified_radius": _hex(s.certified_radius), "proof": s.proof,
            "coordinates": _hex(s.coordinates), "residual": _hex(s.residual),
            "signs": list(s.signs), "lower": _hex(s.lower), "upper": _hex(s.upper),
            "estimate": _hex(s.estimate), "estimate_cost": _hex(s.estimate_cost),
            "radius": _hex(s.radius), "radius_inner": _hex(s.radius_inner),
            "radius_frame": None if s.radius_frame is None else list(s.radius_frame),
            "spread": _hex(s.spread)} for s in r.solutions],
    }


def differences(got: list[dict], want: list[dict], what: str) -> list[str]:
    """One line per snapshot whose answer differs (and which fields)."""
    out = []
    if len(got) != len(want):
        return [f"{what}: {len(got)} snapshots, the reference has {len(want)}"]
    for j, (a, b) in enumerate(zip(got, want)):
        if a != b:
            keys = sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))
            if "solution" in keys and len(a["solution"]) == len(b["solution"]):
                keys.remove("solution")
                for sa, sb in zip(a["solution"], b["solution"]):
                    keys += [f"solution.{k}" for k in sorted(sa) if sa[k] != sb.get(k)]
            out.append(f"{what}: snapshot {j}: {', '.join(keys)}")
    return out


def in_process(problems, repeat: int) -> tuple[list[float], list[float], list]:
    """Per snapshot the least of ``repeat`` solve times, wall and CPU (seconds), and the
    results."""
    wall, cpu, results = [], [], []
    for p in problems:
        best, best_cpu = math.inf, math.inf
        for _ in range(repeat):
            t0, c0 = time.perf_counter(), time.process_time()
            r = locsolve.solve(p)
            best = min(best, time.perf_counter() - t0)
            best_cpu = min(best_cpu, time.process_time() - c0)
        wall.append(best)
        cpu.append(best_cpu)
        results.append(r)
    return wall, cpu, results


def batch_command(folder: Path, jobs: int, repeat: int) -> tuple[list[float], list[float], Path]:
    """Whole-process seconds of ``locsolve solve FOLDER -o OUT --jobs J -q`` (each of
    ``repeat`` runs), wall and CPU (user + system of the command and its workers), and the
    output folder of the last.  Python may write its bytecode caches (an environment with
    ``PYTHONDONTWRITEBYTECODE`` set would have every start compile locsolve's modules from
    source, as no installed copy does), and they are written before the timed runs."""
    exe = Path(sys.executable).with_name("locsolve")
    out = folder.parent / f"out-j{jobs}"
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    subprocess.run([sys.executable, "-m", "compileall", "-q", str(Path(locsolve.__file__).parent)],
                   check=True, stdout=subprocess.DEVNULL, env=env)
    seconds, cpu = [], []
    for _ in range(repeat):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run([str(exe), "solve", str(folder), "-o", str(out), "--jobs", str(jobs),
                        "-q"], check=True, stdout=subprocess.DEVNULL, env=env)
        seconds.append(time.perf_counter() - t0)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
    return seconds, cpu, out


def read_back(problems, out: Path) -> list[dict]:
    """The answers of the batch command's result files (one per snapshot)."""
    from locsolve.io.hdf5 import read_result

    return [answer(read_result(out / f"{p.name}.h5")) for p in problems]


def profile(problems, top: int) -> tuple[str, dict[str, float]]:
    """cProfile of one solve of each snapshot: the ``top`` functions by own time, and each
    stage's cumulative ms a snapshot (profiled)."""
    prof = cProfile.Profile()
    prof.enable()
    for p in problems:
        locsolve.solve(p)
    prof.disable()
    text = io.StringIO()
    stats = pstats.Stats(prof, stream=text)
    stats.sort_stats("tottime").print_stats(top)
    per = 1e3 / len(problems)
    stages = {"total (profiled)": per * sum(
        v[3] for k, v in stats.stats.items()  # type: ignore[attr-defined]
        if k[0].endswith("serial.py") and k[2] == "solve")}
    for name, file, func in STAGES:
        stages[name] = per * sum(v[3] for k, v in stats.stats.items()  # type: ignore[attr-defined]
                                 if k[0].endswith(file) and k[2] == func)
    return text.getvalue(), stages


def trilateration_error(problems, results) -> tuple[float, float, float]:
    """RMSE of the tag against the truth: the estimate's, a plain least-squares
    trilateration's (Gauss-Newton from the anchors' centroid on the range midpoints) and its
    ms a snapshot."""
    est, tri, t_tri = [], [], 0.0
    for p, r in zip(problems, results):
        T = p.truth[-1]
        s = r.solutions[0]
        est.append(float(np.sum((s.estimate[-1] - T) ** 2)))
        t0 = time.perf_counter()
        d = 0.5 * (np.sqrt(p.lower[-1, :-1]) + np.sqrt(p.upper[-1, :-1]))
        x = ANCHORS.mean(axis=0)
        for _ in range(20):
            v = x - ANCHORS
            rho = np.linalg.norm(v, axis=1)
            J = v / rho[:, None]
            step = np.linalg.lstsq(J, d - rho, rcond=None)[0]
            x = x + step
            if np.abs(step).max() < 1e-12:
                break
        t_tri += time.perf_counter() - t0
        tri.append(float(np.sum((x - T) ** 2)))
    return (math.sqrt(np.mean(est)), math.sqrt(np.mean(tri)), 1e3 * t_tri / len(problems))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--snapshots", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeat", type=int, default=3, help="runs of each timing (best/median)")
    ap.add_argument("--jobs", default="1,2", help="the batch command's --jobs, comma-separated")
    ap.add_argument("--top", type=int, default=15, help="profile rows (by own time)")
    ap.add_argument("--no-batch", action="store_true", help="skip the batch command")
    ap.add_argument("--no-profile", action="store_true", help="skip the profile")
    ap.add_argument("--save", type=Path, help="write the in-process answers (JSON)")
    ap.add_argument("--check", type=Path, help="compare the answers with a --save file")
    args = ap.parse_args()

    with tempfile.TemporaryDirectory(prefix="bench-batch-") as tmp:
        folder = Path(tmp) / "snapshots"
        folder.mkdir()
        problems = write_files(campaign(args.snapshots, args.seed), folder)
        locsolve.solve(problems[0])  # warm-up: imports, caches
        times, cpu, results = in_process(problems, args.repeat)
        answers = [answer(r) for r in results]
        rows = [("in-process solve", f"{1e3 * float(np.median(times)):.2f}",
                 f"{len(times) / sum(times):.1f}",
                 f"{1e3 * float(np.median(cpu)):.2f}", "least of runs, per snapshot")]
        problems_bad: list[str] = []
        if args.save:
            args.save.write_text(json.dumps({"snapshots": answers}) + "\n")
        want = json.loads(args.check.read_text())["snapshots"] if args.check else None
        if want is not None:
            problems_bad += differences(answers, want, "in-process")
        if not args.no_batch:
            for jobs in (int(j) for j in args.jobs.split(",") if j):
                secs, cpus, out = batch_command(folder, jobs, args.repeat)
                med = float(np.median(secs))
                rows.append((f"batch command --jobs {jobs}", f"{1e3 * med / len(problems):.2f}",
                             f"{len(problems) / med:.1f}",
                             f"{1e3 * float(np.median(cpus)) / len(problems):.2f}",
                             f"whole process, median of {len(secs)}: {med:.2f} s"))
                if want is not None:
                    problems_bad += differences(read_back(problems, out), want,
                                                f"batch --jobs {jobs}")
        est, tri, t_tri = trilateration_error(problems, results)
        rows.append(("least-squares trilateration", f"{t_tri:.3f}", f"{1e3 / t_tri:.0f}", "",
                     f"tag RMSE {tri:.4f} m (locsolve estimate {est:.4f} m)"))
        print(f"{len(problems)} snapshots (9 points, 2-D, one box each), seed {args.seed}, "
              f"kernel {_kernel()}, {os.cpu_count()} cores")
        print(f"{'what':<30} {'ms/snapshot':>12} {'snapshots/s':>12} {'cpu ms':>8}  note")
        for what, ms, rate, cpu_ms, note in rows:
            print(f"{what:<30} {ms:>12} {rate:>12} {cpu_ms:>8}  {note}")
        if not args.no_profile:
            text, stages = profile(problems, args.top)
            print("\nprofile, ms a snapshot (cumulative, under cProfile):")
            for name, ms in stages.items():
                print(f"  {name:<22} {ms:8.2f}")
            print(text)
        if want is not None:
            for line in problems_bad:
                print(line)
            print(f"check against {args.check}: "
                  + ("the same answers" if not problems_bad
                     else f"{len(problems_bad)} differences"))
            return 1 if problems_bad else 0
    return 0


def _kernel() -> str:
    """The sweep's kernel, and the enclosure's, the sampled radius's walks' and the fits' rows'
    where they differ (``uncertainty.compiled``, ``sampling.compiled``,
    ``levenberg.compiled``)."""
    from locsolve import levenberg, sampling, uncertainty
    from locsolve.bounds import kernel

    others = [f"{what} {name}" for what, module in (("enclosure", uncertainty),
                                                    ("walks", sampling), ("fits", levenberg))
              if (name := "compiled" if module.compiled is not None else "numpy") != kernel.name()]
    return kernel.name() + (f" ({', '.join(others)})" if others else "")


if __name__ == "__main__":
    sys.exit(main())
