#!/usr/bin/env python
"""Benchmark the bnp solver over the corpus in both projection modes.

    python scripts/bench_bnp.py [FILES...] [--json bench-bnp.json] [--repeat 3] [--runs 3]
                                [--max-boxes 5000] [--modes monotone,interval]

Per problem and mode: status, solutions, boxes (total / solution / empty / internal), sweeps
(``stats.reductions``: contraction sweeps), interval-Newton steps (``stats.newton`` where the
solver counts them, else 0), solve seconds (median of --repeat in-process solves, wall clock
and CPU time), microseconds per sweep (the CPU seconds over the sweeps: smoothing and the
search's own work included), and the seconds of a whole process ``locsolve solve FILE --quiet
-o TMP --projection MODE --max-boxes N`` (median of --runs after one warm-up run, wall clock and
CPU time; interpreter start, imports, reading the problem and writing the result included).
Writes the rows as JSON (with which sweep ran: the compiled kernel or numpy, see
locsolve.bounds.kernel) and prints them as a table whose cells are never cut, also when the
output is piped.

Timings on a shared machine are noisy, wall clock most (a process that waits for a core is
charged the wait): compare CPU times, medians, and runs made in turn.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from rich.console import Console
from rich.table import Table

from locsolve.bnp import solve
from locsolve.io import load_problem

try:
    from locsolve.bounds import kernel
except ImportError:  # a tree from before the compiled sweep: numpy only
    kernel = None

ROOT = Path(__file__).resolve().parent.parent

#: (column title, row key, format) of the table
COLUMNS = [
    ("problem", "problem", str),
    ("projection", "projection", str),
    ("status", "status", str),
    ("solutions", "solutions", str),
    ("boxes", "boxes", str),
    ("solution", "solution", str),
    ("empty", "empty", str),
    ("internal", "internal", str),
    ("sweeps", "sweeps", str),
    ("newton", "newton", str),
    ("solve s", "seconds", "{:.3f}".format),
    ("solve cpu s", "cpu_seconds", "{:.3f}".format),
    ("cpu us/sweep", "us_per_sweep", "{:.0f}".format),
    ("process s", "process_seconds", "{:.3f}".format),
    ("process cpu s", "process_cpu_seconds", "{:.3f}".format),
]


def locsolve_command() -> list[str]:
    """The ``locsolve`` script of this interpreter's environment (else ``python -m``)."""
    script = Path(sys.executable).with_name("locsolve")
    if script.exists():
        return [str(script)]
    found = shutil.which("locsolve")
    return [found] if found else [sys.executable, "-m", "locsolve"]


def children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def process_seconds(path: Path, mode: str, max_boxes: int, runs: int) -> tuple[float, float]:
    """Median (wall, CPU) seconds of ``locsolve solve PATH --quiet -o TMP`` (one warm-up
    run first)."""
    times, cpus = [], []
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "result.h5")
        cmd = locsolve_command() + ["solve", str(path), "--quiet", "-o", out,
                                    "--projection", mode, "--max-boxes", str(max_boxes)]
        for k in range(runs + 1):
            t0, c0 = time.perf_counter(), children_cpu()
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
            if k:
                times.append(time.perf_counter() - t0)
                cpus.append(children_cpu() - c0)
    return statistics.median(times), statistics.median(cpus)


def bench(path: Path, mode: str, args) -> dict:
    p = load_problem(path)
    times, cpus, r = [], [], None
    for _ in range(args.repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        r = solve(p, projection=mode, max_boxes=args.max_boxes)
        times.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    s = r.stats
    dt, cpu = statistics.median(times), statistics.median(cpus)
    row = {"problem": p.name, "projection": mode, "status": r.status,
           "solutions": len(r.solutions), "boxes": s.boxes_total,
           "solution": s.boxes_solution, "empty": s.boxes_empty,
           "internal": s.boxes_internal, "reductions": s.reductions,
           "sweeps": s.reductions, "newton": int(getattr(s, "newton", 0) or 0),
           "seconds": dt, "cpu_seconds": cpu, "seconds_all": times, "cpu_seconds_all": cpus,
           "seconds_per_box": dt / max(s.boxes_total, 1),
           "us_per_sweep": 1e6 * cpu / max(s.reductions, 1),
           "wall_us_per_sweep": 1e6 * dt / max(s.reductions, 1)}
    if args.runs > 0:
        row["process_seconds"], row["process_cpu_seconds"] = process_seconds(
            path, mode, args.max_boxes, args.runs)
    return row


def table(rows, title) -> Table:
    t = Table(title=title)
    for name, _, _ in COLUMNS:
        left = name in ("problem", "projection", "status")
        t.add_column(name, justify="left" if left else "right", no_wrap=True)
    for r in rows:
        t.add_row(*[fmt(r[key]) if key in r else "-" for _, key, fmt in COLUMNS])
    return t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("files", nargs="*", type=Path)
    ap.add_argument("--json", type=Path, default=Path("bench-bnp.json"))
    ap.add_argument("--repeat", type=int, default=3, help="in-process solves (median)")
    ap.add_argument("--runs", type=int, default=3,
                    help="whole-process runs (median, after one warm-up); 0: none")
    ap.add_argument("--max-boxes", type=int, default=5000)
    ap.add_argument("--modes", default="monotone,interval")
    args = ap.parse_args()
    if args.repeat < 1 or args.runs < 0:
        ap.error("--repeat must be >= 1 and --runs >= 0")
    files = args.files or sorted((ROOT / "problems").glob("*.yaml"))
    rows = []
    for f in files:
        for mode in args.modes.split(","):
            rows.append(bench(f, mode, args))
            print(f"{rows[-1]['problem']} {mode}: {rows[-1]['seconds']:.3f} s", file=sys.stderr,
                  flush=True)
    sweep = kernel.name() if kernel is not None else "numpy"
    t = table(rows, f"bnp over the corpus (sweep: {sweep}; seconds: median of "
                    f"{args.repeat} solves, process: of {args.runs} runs)")
    # never cut a cell: as wide as the table needs, also when piped (rich's default is 80)
    console = Console()
    width = Console(width=100_000).measure(t).maximum
    if width > console.width:
        console = Console(width=width)
    console.print(t)
    compiled = kernel.compiled if kernel is not None else None
    meta = {"sweep": sweep, "isa": compiled.isa() if compiled is not None else None,
            "python": platform.python_version(), "machine": platform.machine(),
            "repeat": args.repeat, "runs": args.runs, "max_boxes": args.max_boxes}
    args.json.write_text(json.dumps({"meta": meta, "rows": rows}, indent=2) + "\n")
    print(f"written: {args.json}")


if __name__ == "__main__":
    main()
