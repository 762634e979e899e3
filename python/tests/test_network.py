"""taut.network, Network.coupling/draw, taut.evaluate (the keys of
`taut eval --json`) and the errors' Python types."""

import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import taut
from conftest import REPO


def taut_binary():
    """The `taut` binary of this checkout, when one is built."""
    cands = [os.environ.get("TAUT_BIN")]
    if os.environ.get("CARGO_TARGET_DIR"):
        cands.append(os.path.join(os.environ["CARGO_TARGET_DIR"], "release", "taut"))
    cands += [str(REPO / "target" / "release" / "taut"), shutil.which("taut")]
    return next((c for c in cands if c and os.path.isfile(c)), None)


def test_builtins_planar_and_3d():
    assert {"plant1", "plant2", "single-link-pulley"} <= set(taut.builtins())
    p1 = taut.network("plant1")
    assert (p1.n, p1.m, p1.kind) == (4, 6, "planar")
    assert p1.tendons == [f"t{i}" for i in range(1, 7)]
    assert len(p1.coordinates) == 4
    q = np.array([0.3, 0.5, 0.7, 0.9])
    G = p1.coupling(q)
    assert G.shape == (4, 6) and G.dtype == np.float64
    assert np.array_equal(G, taut.evaluate(p1, q, np.zeros(4))["G"])
    p2 = taut.network("plant2")
    assert p2.kind == "3-D" and (p2.n, p2.m) == (21, 24)
    assert len(p2.coordinates) == 21 and p2.coordinates[0].endswith(".theta")
    G2 = p2.coupling()  # the home pose
    assert G2.shape == (21, 24)
    assert "plant2" in repr(p2)


def test_toml_files_round_trip(tmp_path):
    for name in ("plant1", "plant2", "two-link-pulley"):
        net = taut.network(name)
        f = tmp_path / f"{name}-copy.toml"
        f.write_text(net.to_toml())
        back = taut.network(f)
        assert (back.n, back.m, back.kind) == (net.n, net.m, net.kind)
        assert back.tendons == net.tendons
        q = net.default_q + 0.1 * (net.kind == "planar")
        assert np.allclose(back.coupling(q), net.coupling(q), atol=1e-12)


def test_evaluate_has_the_eval_json_keys():
    d = taut.evaluate("plant1", [0.3, 0.5, 0.7, 0.9], [0.1, -0.2, 0.3, 0.0])
    for k in ("network", "q", "tau", "fy", "G", "rank", "s_inf", "s_ls", "t_inf", "t_ls", "margin", "feasible", "infeasible"):
        assert k in d
    assert d["infeasible"] is None and d["rank"] == 4
    assert d["t_inf"].shape == (6,)
    same = taut.saturation(d["G"], d["tau"], d["fy"])
    assert d["s_inf"] == pytest.approx(float(same["s_inf"]), abs=1e-10)
    d3 = taut.evaluate(taut.network("plant2"), tau=np.zeros(21))
    for k in ("nullspace_dim", "solver", "rank"):
        assert k in d3
    assert d3["solver"] in ("facets", "chebyshev")
    with_fy = taut.evaluate("plant1", [0.3, 0.5, 0.7, 0.9], [0.1, -0.2, 0.3, 0.0], fy=50.0)
    assert np.all(with_fy["fy"] == 50.0)


def test_evaluate_infeasible_is_a_state(tmp_path):
    # a tendon whose anchor the tip reaches at θ = 0: zero length there
    f = tmp_path / "touch.toml"
    f.write_text(taut.network("single-link-tensegrity").to_toml().replace("base = [0.5, 0.0]", "base = [0.8660254037844386, 0.0]"))
    net = taut.network(f)
    d = taut.evaluate(net, [0.0], [1.0])
    assert d["G"] is None and d["s_inf"] is None and d["feasible"] is False
    assert "t2" in d["infeasible"] or "zero" in d["infeasible"]
    with pytest.raises(ValueError, match="G\\(q\\) of"):
        net.coupling([0.0])
    ok = taut.evaluate(net, [1.0], [1.0])
    assert ok["infeasible"] is None and ok["G"].shape == (1, 2)
    # a torque the structure cannot hold still has its S∞ (> 1: saturated)
    big = taut.evaluate("single-link-tensegrity", [np.pi / 2], [1e3])
    assert big["feasible"] is False and big["s_inf"] > 1 and big["margin"] < 0


@pytest.mark.skipif(taut_binary() is None, reason="no taut binary built in this checkout")
@pytest.mark.parametrize(
    "net, q, tau",
    [("plant1", "0.3,0.5,0.7,0.9", "0.1,-0.2,0.3,0"), ("plant2", "home", "zero"), ("single-link-tensegrity", "1.2", "5")],
)
def test_evaluate_equals_taut_eval_json(net, q, tau):
    out = subprocess.run([taut_binary(), "eval", net, "--q", q, "--tau", tau, "--json"], check=True, capture_output=True, text=True)
    want = json.loads(out.stdout)
    n = taut.network(net)
    qv = None if q == "home" else [float(v) for v in q.split(",")]
    tv = np.zeros(n.n) if tau == "zero" else [float(v) for v in tau.split(",")]
    got = taut.evaluate(n, qv, tv)
    assert set(got) == set(want)
    for k, v in want.items():
        if isinstance(v, (list, float)):
            assert np.allclose(np.asarray(got[k], dtype=float), np.asarray(v, dtype=float), atol=1e-12), k
        else:
            assert got[k] == v, k


def test_draw_planar_and_3d(tmp_path):
    p1 = taut.network("plant1")
    out = p1.draw([0.3, 0.5, 0.7, 0.9], [0.1, -0.2, 0.3, 0.0], path=tmp_path / "p1.png")
    assert Path(out).is_file() and Path(out).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    out = taut.network("plant2").draw(path=str(tmp_path / "p2.svg"))
    assert Path(out).read_text().lstrip().startswith("<")


def test_errors_are_python_exceptions(tmp_path):
    with pytest.raises(ValueError, match="not a built-in network.*did you mean `plant1`"):
        taut.network("plant9")
    with pytest.raises(FileNotFoundError, match="cannot read network file"):
        taut.network(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[[chains]]\nname = 'c'\n")
    with pytest.raises(ValueError, match="network file"):
        taut.network(bad)
    p1 = taut.network("plant1")
    with pytest.raises(ValueError, match="configuration has 2 entries, network `plant1` has 4 coordinates"):
        p1.coupling([0.0, 1.0])
    with pytest.raises(ValueError, match="tau has 1 entries"):
        taut.evaluate(p1, None, [1.0])
    with pytest.raises(ValueError):
        p1.draw(path=tmp_path / "x.png", width=10, height=10)
    assert issubclass(taut.TautError, RuntimeError)


def test_coordinate_and_force_units_follow_what_each_coordinate_is():
    # Python takes SI values; the units say which: a free bar's x, y, z in
    # metres (its generalized force in N), every angle in radians (N·m).
    p2 = taut.network("plant2")
    lengths = [c.rsplit(".", 1)[1] in ("x", "y", "z") for c in p2.coordinates]
    assert any(lengths) and not all(lengths)
    assert p2.coordinate_units == ["m" if l else "rad" for l in lengths]
    assert p2.force_units == ["N" if l else "Nm" for l in lengths]
    p1 = taut.network("plant1")
    assert p1.coordinate_units == ["rad"] * 4 and p1.force_units == ["Nm"] * 4
