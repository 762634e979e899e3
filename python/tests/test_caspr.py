"""CASPR models through the Python module: loading, cable sets, force
ranges in `evaluate`, errors that name the file."""

import os

import numpy as np
import pytest

import taut

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
POINT = os.path.join(ROOT, "studies", "models", "point_xz")
TEST_POINT = os.path.join(ROOT, "crates", "multibody", "tests", "models", "point_xz_bodies.xml")


def test_a_caspr_model_is_a_network_with_force_ranges():
    net = taut.network(POINT)
    assert (net.n, net.m) == (2, 4)
    assert net.coordinate_units == ["m", "m"]
    # hold the 1.5 kg point at the centre of the frame against gravity
    d = taut.evaluate(net, q=[1.0, 1.0], tau=[0.0, 1.5 * 9.81])
    assert np.all(d["f_min"] == 5.0) and np.all(d["fy"] == 100.0)
    t = d["t_inf"]
    # the tensions give the torque and stay inside [f_min, f_max]
    G = d["G"]
    assert np.allclose(G @ t, [0.0, 1.5 * 9.81], atol=1e-9)
    assert np.all(t >= 5.0 - 1e-9) and np.all(t <= 100.0 + 1e-9)
    # S∞ measures the distance from the ranges' centres
    centre, half = 52.5, 47.5
    assert d["s_inf"] == pytest.approx(np.max(np.abs(t - centre)) / half, rel=1e-9)


def test_cable_sets_are_chosen_by_id():
    assert taut.network(TEST_POINT).m == 4
    assert taut.network(TEST_POINT, cable_set="three").m == 3
    with pytest.raises(ValueError, match="five"):
        taut.network(TEST_POINT, cable_set="five")


def test_a_broken_caspr_file_names_the_file_and_line(tmp_path):
    bodies = open(os.path.join(POINT, "point_xz_bodies.xml")).read()
    (tmp_path / "bad_bodies.xml").write_text(bodies.replace('type="P_XZ"', 'type="P_QQ"'))
    (tmp_path / "bad_cables.xml").write_text(open(os.path.join(POINT, "point_xz_cables.xml")).read())
    with pytest.raises(ValueError, match=r"bad_bodies\.xml:\d+"):
        taut.network(str(tmp_path))
