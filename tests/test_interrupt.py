"""Ctrl-C and SIGTERM during a solve: the partial result is written, marked incomplete."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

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


def test_sigint_during_batch_keeps_finished_results(tmp_path):
    quick = Path(__file__).resolve().parent.parent / "problems" / "robots6.yaml"
    # the four-bar's own solver block makes it run until interrupted
    (tmp_path / "fourbar.yaml").write_text(FOUR_BAR + "solver:\n  tolerance: 1.0e-12\n"
                                           "  max_boxes: 10000000\n")
    proc = _start(["solve", str(quick), "fourbar.yaml", "fourbar.yaml", "-o", "out", "--jobs", "1"],
                  tmp_path)
    deadline = time.monotonic() + 60
    while not (tmp_path / "out" / "robots6.h5").exists() and time.monotonic() < deadline:
        time.sleep(0.1)
    _wait_for_progress(proc, 0.5)
    proc.send_signal(signal.SIGINT)
    time.sleep(0.5)
    proc.send_signal(signal.SIGINT)  # the second Ctrl-C abandons the running solve
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, (out, err)
    rows = json.loads((tmp_path / "out" / "summary.json").read_text())["rows"]
    assert rows[0]["status"] == "complete" and (tmp_path / "out" / "robots6.h5").exists()
    assert [r["status"] for r in rows[1:]] == ["interrupted", "interrupted"]
