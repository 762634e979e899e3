"""Ctrl-C in Python (issue 29, finding 5): SIGINT stops `taut.run` and a
long `taut.saturation` batch within a second, as KeyboardInterrupt; the
interrupted result directory is completed by `resume=True` to the bytes of
a clean run."""

import json
import os
import queue
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest

import taut

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")

# studies/plant1-workspace.toml with 31 steps per axis (923 521 points, ~4 s
# on two cores), in chunks of 4096 points (~40 ms each).
STUDY = """
title = "Plant 1 workspace (interrupt test)"
network = "plant1"
metrics = ["s_inf", "worst_case", "alpha"]
fields = ["worst_case", "alpha"]
yield = 100.0
dtype = "f64"
chunk_points = 4096

[torque_box]
lo = [-5.0, -5.0, -5.0, -5.0]
hi = [5.0, 5.0, 5.0, 5.0]

[[axes]]
name = "theta1"
bind = "q.0"
range = [5.0, 35.0]
steps = 31
unit = "deg"

[[axes]]
name = "theta2"
bind = "q.1"
range = [225.0, 255.0]
steps = 31
unit = "deg"

[[axes]]
name = "theta3"
bind = "q.2"
range = [185.0, 215.0]
steps = 31
unit = "deg"

[[axes]]
name = "theta4"
bind = "q.3"
range = [125.0, 155.0]
steps = 31
unit = "deg"

[[reduce]]
metric = "worst_case"
over = ["theta3", "theta4"]
ops = ["min", "mean", "feasible_fraction"]

[[reduce]]
metric = "s_inf"
over = ["theta1", "theta2", "theta3", "theta4"]
ops = ["max", "min", "feasible_fraction"]
"""

# Within this long of SIGINT the KeyboardInterrupt must have arrived (the
# issue: within a second; the rest is the child's scheduling slack).
PROMPT = 1.5

# Longest wait for any line of the child before the test fails.
LINE_WAIT = 60


def interrupt_child(code, after):
    """Runs `code` in a child interpreter, sends it SIGINT `after` seconds
    after it prints "start", and returns (seconds from the signal to its
    "interrupted" line, its output). The child prints "interrupted T" with
    its clock when the KeyboardInterrupt reaches it, "finished" if none did."""
    prog = textwrap.dedent(
        """
        import signal, sys, time
        import numpy as np
        import taut
        # Python leaves SIGINT ignored when it starts with it ignored (a job
        # started in the background by a non-interactive shell, as CI runners
        # may): Ctrl-C's handler as an interactive session has it.
        signal.signal(signal.SIGINT, signal.default_int_handler)
        print("start", flush=True)
        try:
        """
    ) + textwrap.indent(textwrap.dedent(code), "    ") + textwrap.dedent(
        """
        except KeyboardInterrupt:
            print("interrupted", time.time(), flush=True)
            # the module still works after an interrupt
            r = taut.saturation([[1.0, -1.0]], [0.5], 1.0)
            print("after", float(r["s_inf"]), flush=True)
        else:
            print("finished", flush=True)
        """
    )
    p = subprocess.Popen([sys.executable, "-c", prog], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # the child's lines, read on a thread so that a child that hangs fails
    # the test (after LINE_WAIT) instead of blocking it
    lines = queue.Queue()
    reader = threading.Thread(target=lambda: [lines.put(x) for x in p.stdout] + [lines.put("")], daemon=True)
    reader.start()

    def next_line():
        try:
            return lines.get(timeout=LINE_WAIT)
        except queue.Empty:
            return "(no line in time)"

    try:
        first = next_line().strip()
        assert first == "start", (first, p.stderr.read() if p.poll() is not None else "")
        time.sleep(after)
        sent = time.time()
        p.send_signal(signal.SIGINT)
        line = next_line().split()
        rest = []
        while True:
            x = next_line()
            if not x or x.startswith("(no line"):
                break
            rest.append(x)
        p.wait(timeout=LINE_WAIT)
        out, err = "".join(rest), p.stderr.read()
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert p.returncode == 0, (p.returncode, line, out, err[-3000:])
    assert line and line[0] == "interrupted", ("the work finished before the signal, or failed", line, out, err[-3000:])
    assert "after 0.5" in out, (out, err[-3000:])
    return float(line[1]) - sent, err


def fields(out):
    m = json.loads((Path(out) / "manifest.json").read_text())
    return m, {f["file"]: (Path(out) / f["file"]).read_bytes() for f in m["fields"]}


def test_ctrl_c_stops_a_run_and_resume_completes_it(tmp_path):
    study = tmp_path / "workspace.toml"
    study.write_text(STUDY)
    clean = tmp_path / "clean"
    t0 = time.monotonic()
    taut.run(study, clean, backend="cpu", progress=False, threads=2, xarray=False)
    took = time.monotonic() - t0
    assert took > 1.0, f"the study ran in {took:.2f} s: too short to interrupt"
    part = tmp_path / "part"
    delay, err = interrupt_child(
        f"taut.run({str(study)!r}, {str(part)!r}, backend='cpu', progress=False, threads=2, xarray=False)",
        # early in the run, well before it could finish
        after=min(0.5, took / 8),
    )
    assert delay < PROMPT, f"KeyboardInterrupt {delay:.2f} s after SIGINT (the clean run took {took:.2f} s)"
    assert not (part / "manifest.json").exists()
    # the directory resumes to the clean run's bytes
    taut.run(study, part, backend="cpu", progress=False, resume=True, threads=2, xarray=False)
    m, got = fields(part)
    _, want = fields(clean)
    assert got.keys() == want.keys() and len(got) == 2
    for name in want:
        assert got[name] == want[name], name
    assert m["chunks_reused"] > 0 and m["chunks_computed"] > 0, m
    for csv in clean.glob("*.csv"):
        assert (part / csv.name).read_bytes() == csv.read_bytes(), csv.name


def test_ctrl_c_stops_a_long_saturation_batch():
    # 8 × 16 matrices, ~19 ms a point (measured 1.5 s for 80 a core on the
    # 2-core development machine): ~9 s of work on every core, interrupted
    # after 0.5 s
    points = 480 * (os.cpu_count() or 1)
    delay, _ = interrupt_child(
        f"""
        rng = np.random.default_rng(7)
        G = rng.normal(size=({points}, 8, 16))
        tau = rng.normal(size=({points}, 8))
        taut.saturation(G, tau, 1.0)
        """,
        after=0.5,
    )
    assert delay < PROMPT, f"KeyboardInterrupt {delay:.2f} s after SIGINT"
