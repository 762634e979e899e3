"""The number and size guards of the Python API (issue 29, finding 4):
`taut.saturation` evaluates a problem scaled by any factor as the problem
itself (S∞, S₂ and the tensions are invariant under scaling G and τ
together, and the yields and τ together), gives reason 5 where the scaled
numbers are beyond the range taut evaluates, and checks sizes before it
allocates anything."""

import subprocess
import sys
import textwrap

import numpy as np
import pytest

import taut
from conftest import linprog_s_inf


def cases(rng, count):
    """Random well-posed problems: G (n × m), τ in range(G), yields."""
    out = []
    for _ in range(count):
        n = int(rng.integers(1, 5))
        m = int(rng.integers(n, n + 4))
        G = rng.normal(size=(n, m))
        fy = rng.uniform(0.5, 5.0, size=m)
        tau = G @ (rng.uniform(-0.5, 1.5, size=m) * fy)
        out.append((G, tau, fy))
    return out


def same(a, b):
    """Bit for bit, NaN equal to NaN."""
    return np.array_equal(a, b, equal_nan=True)


@pytest.mark.parametrize("power", [-1000, -664, -100, -1, 1, 100, 664, 1000])
def test_power_of_two_scalings_give_the_same_bits(rng, power):
    c = 2.0**power
    for G, tau, fy in cases(rng, 40):
        base = taut.saturation(G, tau, fy, tensions=True)
        fast = taut.saturation(G, tau, fy)
        assert base["reason"] == 0 and fast["reason"] == 0
        # G and τ scaled together: the same problem
        g = taut.saturation(G * c, tau * c, fy, tensions=True)
        # the yields and τ scaled together: the tensions scale with them
        f = taut.saturation(G, tau * c, fy * c, tensions=True)
        for out in (g, f):
            assert out["reason"] == 0, (power, G, tau, fy, out)
            assert same(out["s_inf"], base["s_inf"]) and same(out["s_ls"], base["s_ls"]), (power, G, tau, fy)
        assert same(g["t_inf"], base["t_inf"]) and same(g["t_ls"], base["t_ls"])
        assert same(f["t_inf"], base["t_inf"] * c) and same(f["t_ls"], base["t_ls"] * c)
        for scaled in ((G * c, tau * c, fy), (G, tau * c, fy * c)):
            out = taut.saturation(*scaled)
            assert same(out["s_inf"], fast["s_inf"]) and same(out["s_ls"], fast["s_ls"])


def test_the_issues_examples_evaluate_as_the_unscaled_problem(rng):
    for G, tau, fy in cases(rng, 40):
        want = linprog_s_inf(G, tau, fy)
        base = taut.saturation(G, tau, fy)
        for scaled in (
            (G, tau * 1e300, fy * 1e300),
            (G * 1e200, tau * 1e200, fy),
            (G * 1e-200, tau * 1e-200, fy),
            (G * 1e150, tau * 1e-150, fy * 1e-300),
        ):
            out = taut.saturation(*scaled, tensions=True)
            assert out["reason"] == 0, (scaled, out)
            assert abs(float(out["s_inf"]) - want) <= 1e-8 * max(1.0, want), (scaled, float(out["s_inf"]), want)
            assert float(out["s_ls"]) == pytest.approx(float(base["s_ls"]), rel=1e-12, abs=1e-12)
        # yields of 1e300 alone: τ is nothing against them, so S∞ is that of τ = 0
        zero = linprog_s_inf(G, np.zeros_like(tau), fy)
        out = taut.saturation(G, tau, fy * 1e300)
        assert out["reason"] == 0
        assert abs(float(out["s_inf"]) - zero) <= 1e-8 * max(1.0, zero), (G, fy, float(out["s_inf"]), zero)


def test_beyond_the_range_taut_evaluates_is_reason_5():
    G = np.array([[1.0, -1.0], [0.5, 0.25]])
    ok = taut.saturation(G, [0.5, 0.1], [1.0, 2.0])
    assert ok["reason"] == 0
    # yields 1e13 apart, τ 1e13 beyond G·f_y: reason 5 (not a value flagged ok)
    out = taut.saturation(
        np.stack([G, G, G, G * 1e-300]),
        np.array([[0.5, 0.1], [0.5, 0.1], [1e13, 0.0], [0.5, 0.1]]),
        np.array([[1.0, 2.0], [1.0, 1e-13], [1.0, 2.0], [1e-300, 1e-300]]),
        tensions=True,
    )
    assert list(out["reason"]) == [0, 5, 5, 5]
    for k in ("s_inf", "s_ls", "t_inf", "t_ls"):
        assert np.isnan(out[k][1:]).all()
    assert taut.REASONS[5].startswith("beyond the numeric range")
    # non-finite input is still reason 2
    bad = taut.saturation(G, [np.inf, 0.0], 1.0)
    assert bad["reason"] == 2


def run_limited(code):
    """`code` in a child interpreter limited to 4 GiB of address space, so
    that an allocation the guards miss fails there instead of here."""
    prog = textwrap.dedent(
        """
        import resource
        resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30))
        import numpy as np, taut
        def raises(f, match):
            try:
                f()
            except ValueError as e:
                assert match in str(e), (match, str(e))
                print("ValueError:", e)
            else:
                raise AssertionError("no ValueError: " + match)
        """
    ) + textwrap.dedent(code)
    r = subprocess.run([sys.executable, "-c", prog], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, (r.returncode, r.stdout, r.stderr[-3000:])
    return r.stdout


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="RLIMIT_AS limits the address space on Linux")
def test_sizes_are_checked_before_allocating():
    out = run_limited(
        """
        wide = np.broadcast_to(np.zeros(1), (1, 2**31))
        raises(lambda: taut.saturation(wide, np.zeros(1), 1.0), "(1, 2147483648)")
        iwide = np.broadcast_to(np.zeros(1, dtype=np.int32), (1, 2**31))
        raises(lambda: taut.saturation(iwide, np.zeros(1), 1.0), "(1, 2147483648)")
        tall = np.broadcast_to(np.zeros(1), (2**20, 2))
        raises(lambda: taut.saturation(tall, np.zeros(2**20), 1.0), "(1048576, 2)")
        # a batch of 2^40 points broadcast from one: its outputs alone would be terabytes
        G = np.broadcast_to(np.eye(2), (2**40, 2, 2))
        raises(lambda: taut.saturation(G, np.zeros(2), 1.0), "(1099511627776,)")
        raises(lambda: taut.saturation(np.eye(2), np.broadcast_to(np.zeros(2), (2**20, 2**20, 2)), 1.0), "(1048576, 1048576)")
        raises(lambda: taut.saturation(np.eye(2), np.zeros(2), np.broadcast_to(np.ones(2), (2**36, 2)), tensions=True), "(68719476736,)")
        # the same guard on the network's entry points
        net = taut.network("plant1")
        huge = np.broadcast_to(np.zeros(1), (2**31,))
        raises(lambda: net.coupling(huge), "2147483648")
        raises(lambda: taut.evaluate(net, huge, np.zeros(4)), "2147483648")
        raises(lambda: taut.evaluate(net, None, huge), "2147483648")
        # a batch that fits still runs
        r = taut.saturation(np.broadcast_to(np.array([[1.0, -1.0]]), (1000, 1, 2)), np.zeros(1), 1.0)
        assert (r["reason"] == 0).all() and r["s_inf"].shape == (1000,)
        print("done")
        """
    )
    assert out.strip().endswith("done")
