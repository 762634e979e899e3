"""python/examples/fig3.py runs headless and writes its PNG."""

import os
import subprocess
import sys

from conftest import REPO

EXAMPLE = REPO / "python" / "examples" / "fig3.py"


def test_fig3_example_writes_its_png(tmp_path):
    env = dict(os.environ, MPLBACKEND="Agg")
    env.pop("DISPLAY", None)
    png = tmp_path / "fig" / "fig3-matplotlib.png"
    r = subprocess.run(
        [sys.executable, str(EXAMPLE), "--out", str(tmp_path / "out"), "--png", str(png), "--backend", "cpu"],
        capture_output=True,
        text=True,
        env=env,
        cwd=tmp_path,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    assert png.is_file() and png.stat().st_size > 20_000
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    from matplotlib import image

    h, w = image.imread(png).shape[:2]
    assert (w, h) == (1650, 528)
    # the study's own figure is there too (written by taut.run)
    assert (tmp_path / "out" / "fig3.png").is_file()
    # a second run reads the finished result instead of running again
    r = subprocess.run([sys.executable, str(EXAMPLE), "--out", str(tmp_path / "out"), "--png", str(png)], capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0, r.stderr
