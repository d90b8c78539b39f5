"""Ctrl-C and SIGTERM during a solve: the partial result is written, marked incomplete; in a
batch, once lets the running solves finish, twice (or SIGTERM) has them write what they found."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from conftest import PROBLEMS
from locsolve.io.hdf5 import read_result

FOUR_BAR = ("locsolve: 1\nname: four-bar\ndimension: 2\npoints: [A, B, C, D]\nunknown_max: 10\n"
            "distances:\n  - {pair: [A, B], value: 2}\n  - {pair: [B, C], value: 3}\n"
            "  - {pair: [C, D], value: 2.5}\n  - {pair: [D, A], value: 3.5}\n")


def _start(args, cwd):
    return subprocess.Popen([sys.executable, "-m", "locsolve", *args], cwd=cwd,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for_progress(proc, seconds=2.0):
    # give the interpreter time to import and start searching
    time.sleep(seconds)
    assert proc.poll() is None, proc.communicate()


@pytest.mark.parametrize("sig,code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signal_writes_partial_result(tmp_path, sig, code):
    (tmp_path / "fourbar.yaml").write_text(FOUR_BAR)
    proc = _start(["solve", "fourbar.yaml", "--max-boxes", "10000000",
                   "--tolerance", "1e-12"], tmp_path)
    _wait_for_progress(proc)
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == code, (out, err)
    assert "Traceback" not in err
    data = read_result(tmp_path / "fourbar.h5")
    assert data.status == "incomplete"
    assert data.stats.boxes_pending > 0 and data.stats.boxes_total > 0
    assert "interrupted" in data.stop_reason
    assert sorted(os.listdir(tmp_path)) == ["fourbar.h5", "fourbar.yaml"]  # no temp file


class Batch:
    """``locsolve ARGS`` in a session of its own (a process group: what Ctrl-C signals), with
    its stderr read as it comes, so a test can wait for evidence and not for a fixed time."""

    def __init__(self, args, cwd):
        self.proc = subprocess.Popen([sys.executable, "-m", "locsolve", *args], cwd=cwd,
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                     start_new_session=True)
        self.err: list[str] = []
        self.out: list[str] = []
        self._readers = [threading.Thread(target=self._read, args=(s, into), daemon=True)
                         for s, into in ((self.proc.stderr, self.err), (self.proc.stdout, self.out))]
        for t in self._readers:
            t.start()

    @staticmethod
    def _read(stream, into):
        for line in stream:
            into.append(line)

    def wait_for(self, what, ready, seconds=120.0):
        deadline = time.monotonic() + seconds
        while not ready():
            assert self.proc.poll() is None, (what, "".join(self.out), "".join(self.err))
            assert time.monotonic() < deadline, (what, "".join(self.out), "".join(self.err))
            time.sleep(0.05)

    def said(self, text):
        return lambda: any(text in line for line in self.err)

    def workers(self):
        """The pool's worker processes (spawned children of the batch)."""
        found = []
        for stat in Path("/proc").glob("[0-9]*/stat"):
            try:
                ppid = int(stat.read_text().rsplit(")", 1)[1].split()[1])
                cmdline = (stat.parent / "cmdline").read_bytes()
            except (OSError, IndexError, ValueError):
                continue
            if ppid == self.proc.pid and b"spawn_main" in cmdline:
                found.append(int(stat.parent.name))
        return found

    def ctrl_c(self, sig=signal.SIGINT):
        os.killpg(self.proc.pid, sig)  # as a terminal does: the batch and its workers

    def finish(self, seconds=120.0):
        try:
            code = self.proc.wait(timeout=seconds)
        finally:
            if self.proc.poll() is None:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait()
        for t in self._readers:
            t.join(timeout=10)
        self.proc.stdout.close()
        self.proc.stderr.close()
        return code, "".join(self.out), "".join(self.err)


@pytest.fixture
def proc():
    """These tests find the pool's workers in /proc (Linux, as on CI): elsewhere they fail."""
    assert Path("/proc/self/stat").exists(), "no /proc: these tests find the workers there"


needs_proc = pytest.mark.usefixtures("proc")


def _rows(folder):
    return json.loads((folder / "summary.json").read_text())["rows"]


def _fourbars(tmp_path, *names, solver="  tolerance: 1.0e-12\n  max_boxes: 10000000\n"):
    """Four-bar problems whose solver block makes them run until interrupted (or to a time
    limit given in ``solver``)."""
    for name in names:
        (tmp_path / f"{name}.yaml").write_text(FOUR_BAR + "solver:\n" + solver)
    return [f"{name}.yaml" for name in names]


@needs_proc
def test_first_ctrl_c_in_a_batch_lets_the_running_solves_finish(tmp_path):
    # two workers, three files: a and b run (to their 3 s time limit), c is not started
    files = _fourbars(tmp_path, "a", "b", "c", solver="  tolerance: 1.0e-12\n"
                      "  max_boxes: 10000000\n  time_limit: 3\n")
    batch = Batch(["solve", *files, "-o", "out", "--jobs", "2"], tmp_path)
    try:
        batch.wait_for("two busy workers", lambda: len(batch.workers()) == 2)
        batch.ctrl_c()
        batch.wait_for("the notice", batch.said("SIGINT: the running solves go on to their end"))
    finally:
        code, out, err = batch.finish()
    assert code == 130, (out, err)
    rows = _rows(tmp_path / "out")
    assert [(r["problem"], r["status"]) for r in rows] == [
        ("a", "incomplete"), ("b", "incomplete"), ("c", "interrupted")], rows
    for name in "ab":  # they ran to their own end, not stopped by the signal
        data = read_result(tmp_path / "out" / f"{name}.h5")
        assert data.stop_reason == "time limit reached (3 s)" and data.stats.boxes_total > 0
    assert rows[2]["error"] == "not started: the batch was interrupted by SIGINT"
    assert not (tmp_path / "out" / "c.h5").exists()
    assert "Traceback" not in err and "c  " in out and "not started" in out


@needs_proc
@pytest.mark.parametrize("signals,code", [([signal.SIGINT, signal.SIGINT], 130),
                                          ([signal.SIGTERM], 143)])
def test_second_ctrl_c_or_sigterm_stops_the_running_solves_and_writes_them(tmp_path, signals,
                                                                          code):
    files = _fourbars(tmp_path, "a", "b", "c")
    batch = Batch(["solve", *files, "-o", "out", "--jobs", "2"], tmp_path)
    notices = {1: "the running solves go on to their end", 2: "the running solves stop"}
    try:
        batch.wait_for("two busy workers", lambda: len(batch.workers()) == 2)
        for k, sig in enumerate(signals, 1):
            # the first to the group (Ctrl-C), the second to the batch alone
            batch.ctrl_c(sig) if k == 1 else batch.proc.send_signal(sig)
            stage = 2 if sig == signal.SIGTERM else k
            batch.wait_for(f"notice {k}", batch.said(notices[stage]))
    finally:
        status, out, err = batch.finish()
    assert status == code, (out, err)
    rows = _rows(tmp_path / "out")
    assert [r["status"] for r in rows] == ["incomplete", "incomplete", "interrupted"], rows
    name = signal.Signals(signals[-1]).name
    for row in rows[:2]:
        data = read_result(tmp_path / "out" / Path(row["result"]).name)
        assert data.status == "incomplete" and data.stats.boxes_pending > 0
        assert data.stop_reason == f"interrupted by {name}"
    assert sorted(os.listdir(tmp_path / "out")) == ["a.h5", "b.h5", "summary.json"]
    assert "Traceback" not in err


def test_sigint_during_batch_keeps_finished_results(tmp_path):
    quick = PROBLEMS / "robots6.yaml"
    files = _fourbars(tmp_path, "fourbar")
    batch = Batch(["solve", str(quick), *files, *files, "-o", "out", "--jobs", "1"], tmp_path)
    try:
        batch.wait_for("the first result", (tmp_path / "out" / "robots6.h5").exists)
        time.sleep(1.0)  # the next file starts at once, in this process
        batch.proc.send_signal(signal.SIGINT)
        batch.wait_for("the first notice", batch.said("the running solves go on to their end"))
        batch.proc.send_signal(signal.SIGINT)  # the second Ctrl-C stops the running solve
    finally:
        code, out, err = batch.finish()
    assert code == 130, (out, err)
    rows = _rows(tmp_path / "out")
    assert rows[0]["status"] == "complete" and (tmp_path / "out" / "robots6.h5").exists()
    assert [r["status"] for r in rows[1:]] == ["incomplete", "interrupted"]
    data = read_result(tmp_path / "out" / "fourbar.h5")  # written, with what it found
    assert data.status == "incomplete" and data.stats.boxes_pending > 0
    assert data.stop_reason == "interrupted by SIGINT"
    assert rows[2]["error"] == "not started: the batch was interrupted by SIGINT"


@needs_proc
@pytest.mark.parametrize("sig,code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_stops_one_solve_split_over_workers_within_a_sweep(tmp_path, sig, code):
    """Issue 24, item 4: Ctrl-C (to the process group, as a terminal sends it) or SIGTERM on
    one problem split over two workers stops it as a serial solve stops: within a sweep, the
    partial result written (incomplete, what the workers had pending kept as pending)."""
    (tmp_path / "fourbar.yaml").write_text(FOUR_BAR)
    run = Batch(["solve", "fourbar.yaml", "--jobs", "2", "--max-boxes", "100000000",
                 "--tolerance", "1e-12"], tmp_path)
    run.wait_for("two workers", lambda: len(run.workers()) == 2)
    time.sleep(1.0)  # the workers are searching their shares
    sent = time.monotonic()
    run.ctrl_c(sig)
    code_, out, err = run.finish(seconds=60)
    took = time.monotonic() - sent
    assert code_ == code, (out, err)
    assert "Traceback" not in err
    data = read_result(tmp_path / "fourbar.h5")
    assert data.status == "incomplete" and "interrupted" in data.stop_reason
    assert data.stats.boxes_pending > 0 and data.stats.boxes_total > 0
    # before: still running 100 s after the signal; a sweep of the four-bar is microseconds,
    # so what is left is the finish, the write and the start of two processes' shutdown
    assert took < 30, took


@needs_proc
def test_a_split_solve_keeps_its_time_limit():
    """Issue 24, item 5: the workers' searches share one deadline; the result says so."""
    from locsolve.bnp.split import split_solve
    from locsolve.executors import executor
    from locsolve.io import load_problem

    p = load_problem(str(PROBLEMS / "fourbar-flex.yaml"))
    start = time.monotonic()
    with executor(2) as ex:
        r = split_solve(p, ex, tolerance=1e-9, max_boxes=100_000_000, time_limit=2.0)
    took = time.monotonic() - start
    assert r.status == "incomplete" and r.stop_reason == "time limit reached (2 s)"
    assert r.stats.boxes_total > 0 and r.stats.boxes_pending > 0
    # the limit, the workers' start and the finish: not the 2.4 x of before
    assert took < 2.0 + 15, took


def test_a_stop_flag_crosses_processes_and_fires_when_its_owner_is_gone(tmp_path):
    """The flag the workers of a split solve poll: set in one process, seen in another; a
    flag whose owner has died fires on its own, so no worker runs on for nobody."""
    import pickle

    from locsolve.executors import StopFlag

    flag = StopFlag()
    try:
        copy = pickle.loads(pickle.dumps(flag))
        assert copy() is None
        flag.set("interrupted by SIGINT")
        time.sleep(2 * StopFlag.EVERY)
        assert copy() == "interrupted by SIGINT"
    finally:
        flag.close()
    orphan = pickle.loads(pickle.dumps(StopFlag()))
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    orphan.owner = child.pid  # a process that has ended
    assert orphan() == "interrupted: the solving process is gone"
