"""taut.saturation against scipy's HiGHS LP, shapes, broadcasting, reasons
and input errors."""

import numpy as np
import pytest

import taut
from conftest import linprog_s_inf


def random_case(rng):
    """A random G (n = 1..6, rank-deficient one time in three), yields and
    a torque in range(G)."""
    n = int(rng.integers(1, 7))
    m = int(rng.integers(max(1, n - 2), n + 5))
    r = min(n, m)
    if rng.random() < 1 / 3 and r > 1:
        r = int(rng.integers(1, r))
    G = rng.normal(size=(n, r)) @ rng.normal(size=(r, m))
    fy = rng.uniform(0.5, 5.0, size=m)
    t0 = rng.uniform(-0.5, 1.5, size=m) * fy
    tau = G @ t0
    return G, tau, fy, r


def test_equals_linprog_on_500_random_matrices(rng):
    checked = deficient = 0
    worst = 0.0
    for _ in range(600):
        G, tau, fy, r = random_case(rng)
        got = taut.saturation(G, tau, fy)
        want = linprog_s_inf(G, tau, fy)
        assert want is not None, (G, tau)
        assert got["reason"] == 0
        err = abs(float(got["s_inf"]) - want)
        worst = max(worst, err)
        assert err <= 1e-8 * max(1.0, abs(want)), (G, tau, fy, float(got["s_inf"]), want)
        # S₂ is a feasible point's saturation: never below the optimum
        assert float(got["s_ls"]) >= want - 1e-8
        checked += 1
        deficient += r < min(G.shape)
    assert checked >= 500 and deficient >= 100, (checked, deficient)


def test_batched_equals_pointwise_and_linprog(rng):
    cases = [random_case(rng) for _ in range(50)]
    n, m = 4, 6
    G = rng.normal(size=(50, n, m))
    tau = rng.normal(size=(50, n))
    fy = rng.uniform(1, 3, size=(50, m))
    out = taut.saturation(G, tau, fy, tensions=True)
    for k in range(50):
        one = taut.saturation(G[k], tau[k], fy[k])
        assert np.isclose(out["s_inf"][k], one["s_inf"], rtol=0, atol=1e-11)
        assert out["s_ls"][k] == pytest.approx(float(one["s_ls"]), abs=1e-11)
        want = linprog_s_inf(G[k], tau[k], fy[k])
        assert abs(out["s_inf"][k] - want) <= 1e-8 * max(1, want)
        # the tensions reach the values and produce the torque
        t = out["t_inf"][k]
        assert np.allclose(G[k] @ t, tau[k], atol=1e-9)
        assert np.max(np.abs(2 * t / fy[k] - 1)) == pytest.approx(out["s_inf"][k], abs=1e-9)
        t2 = out["t_ls"][k]
        assert np.max(np.abs(2 * t2 / fy[k] - 1)) == pytest.approx(out["s_ls"][k], abs=1e-9)
    del cases


def test_shapes_and_broadcasting(rng):
    G = rng.normal(size=(3, 1, 4, 6))
    tau = rng.normal(size=(5, 4))
    out = taut.saturation(G, tau, 2.0)
    assert out["s_inf"].shape == (3, 5) and out["s_ls"].shape == (3, 5)
    assert out["reason"].shape == (3, 5) and out["reason"].dtype == np.int8
    for i in range(3):
        for j in range(5):
            one = taut.saturation(G[i, 0], tau[j], np.full(6, 2.0))
            assert out["s_inf"][i, j] == pytest.approx(float(one["s_inf"]), abs=1e-12)
    # one G, many torques; per-point yields
    fy = rng.uniform(1, 2, size=(7, 6))
    out = taut.saturation(G[0, 0], rng.normal(size=(7, 4)), fy, tensions=True)
    assert out["s_inf"].shape == (7,) and out["t_inf"].shape == (7, 6) and out["t_ls"].shape == (7, 6)
    # a single point gives 0-d arrays
    one = taut.saturation(G[0, 0], tau[0], 1.0)
    assert one["s_inf"].shape == () and one["reason"].shape == ()
    # metrics
    only = taut.saturation(G, tau, 2.0, metrics=("s_ls",))
    assert set(only) == {"s_ls", "reason"}
    only = taut.saturation(G, tau, 2.0, metrics="s_inf")
    assert set(only) == {"s_inf", "reason"}
    # empty batches
    empty = taut.saturation(np.zeros((0, 4, 6)), np.zeros((0, 4)), 1.0)
    assert empty["s_inf"].shape == (0,)
    # integer and list input converts
    out = taut.saturation([[1, -1]], [0], [2, 2])
    assert float(out["s_inf"]) == pytest.approx(0.0, abs=1e-12)


def test_single_link_pulley_closed_form():
    # G = r[1 −1]: S∞ = |τ| / (r f_y) (studies/paper-fig3.toml)
    r, fy = 0.1, 100.0
    tau = np.linspace(-20, 20, 41)[:, None]
    out = taut.saturation(np.array([[r, -r]]), tau, fy)
    assert np.allclose(out["s_inf"], np.abs(tau[:, 0]) / (r * fy), atol=1e-12)


def test_outside_range_is_nan_with_reason(rng):
    n, m = 4, 6
    A = rng.normal(size=(n, 2)) @ rng.normal(size=(2, m))  # rank 2
    t = rng.uniform(0, 1, size=m)
    inside = A @ t
    outside = inside + 0.5 * np.linalg.svd(A)[0][:, -1]
    out = taut.saturation(A, np.stack([inside, outside]), 1.0, tensions=True)
    assert list(out["reason"]) == [0, 1]
    assert np.isfinite(out["s_inf"][0]) and np.isnan(out["s_inf"][1])
    assert np.isnan(out["s_ls"][1]) and np.isnan(out["t_inf"][1]).all() and np.isnan(out["t_ls"][1]).all()
    assert linprog_s_inf(A, outside, np.ones(m)) is None
    assert "range(G)" in taut.REASONS[1]
    # non-finite input and non-positive yields: reason 2
    bad = taut.saturation(np.stack([A, A, A]), np.stack([inside, inside * np.nan, inside]), np.array([1.0, 1.0, -1.0])[:, None] * np.ones(m))
    assert list(bad["reason"]) == [0, 2, 2]
    assert np.isnan(bad["s_inf"][1:]).all()


@pytest.mark.parametrize(
    "G, tau, fy, match",
    [
        (np.zeros(3), np.zeros(1), 1.0, r"G must have shape \(\.\.\., n, m\); got \(3,\)"),
        (np.zeros((4, 6)), np.zeros(3), 1.0, r"tau must have shape \(\.\.\., n\) = \(\.\.\., 4\)"),
        (np.zeros((4, 6)), np.zeros(4), np.ones(5), r"yields must be a scalar or have shape \(\.\.\., m\) = \(\.\.\., 6\)"),
        (np.zeros((2, 4, 6)), np.zeros((3, 4)), 1.0, r"do not broadcast"),
        (np.zeros((4, 0)), np.zeros(4), 1.0, r"n, m >= 1"),
        (np.zeros((4, 6), dtype=complex), np.zeros(4), 1.0, r"G must be real numbers"),
        (np.zeros((4, 6)), np.array(["a"] * 4), 1.0, r"tau must be real numbers"),
        (np.zeros((4, 6)), np.zeros(4), "x", r"yields must be real numbers"),
    ],
)
def test_wrong_shapes_and_dtypes_raise_value_error(G, tau, fy, match):
    with pytest.raises(ValueError, match=match):
        taut.saturation(G, tau, fy)


def test_unknown_metric_raises():
    with pytest.raises(ValueError, match="unknown metric 'margin'"):
        taut.saturation(np.ones((1, 2)), [0.0], 1.0, metrics=("margin",))


def test_float32_and_non_contiguous_input(rng):
    G = rng.normal(size=(6, 4, 10))[:, :, ::2]  # (6, 4, 5), strided
    tau = rng.normal(size=(4, 6)).T  # (6, 4), Fortran order
    a = taut.saturation(G.astype(np.float32), tau, 1.0)
    b = taut.saturation(np.ascontiguousarray(G.astype(np.float32).astype(np.float64)), np.ascontiguousarray(tau), 1.0)
    assert np.array_equal(a["s_inf"], b["s_inf"], equal_nan=True)


def test_the_gil_is_released(rng):
    """Another Python thread runs while a large batch computes."""
    import threading

    G = rng.normal(size=(300_000, 4, 6))
    tau = rng.normal(size=(300_000, 4))
    done = threading.Event()
    ticks = []

    def work():
        taut.saturation(G, tau, 1.0)
        done.set()

    t = threading.Thread(target=work)
    t.start()
    while not done.is_set():
        ticks.append(1)  # only runs while the worker does not hold the GIL
        done.wait(0.001)
    t.join()
    assert len(ticks) > 5
