"""Property tests of `taut.saturation` (issue 29): random dtypes, batch
shapes, memory layouts (slices, transposes, Fortran order, negative and
zero strides) and values (NaN, ±inf, the largest and the subnormal floats,
problems scaled by up to 1e±300). Whatever comes in, the call raises
ValueError or TypeError, or each point has reason ≠ 0 and NaN values, or
its S∞ equals scipy's LP (HiGHS) of the same problem; reason 5 exactly when
the problem is beyond the guard's range, the tensions produce τ and reach
the values.

The LP is given the problem scaled to a largest |G| and yield of 1 (by the
test's own arithmetic, not powers of two): the same S∞, in numbers HiGHS's
absolute tolerances fit. Deterministic (derandomized, no example database),
a few seconds."""

import warnings

import numpy as np
import pytest
from conftest import linprog_s_inf

import taut

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

SETTINGS = dict(
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

FLOATS = [np.float64, np.float32, np.float16]
INTS = [np.int64, np.int32, np.int8, np.uint8]
SPECIAL = [np.nan, np.inf, -np.inf, 0.0, 5e-324, -5e-324, 1.7976931348623157e308, -1.7976931348623157e308, 1e-300]
LAYOUTS = ["C", "F", "slice", "reverse", "swap", "broadcast"]


def laid_out(a, layout, rng):
    """`a` (values kept, except "broadcast": its first point repeated) in
    another memory layout."""
    if a.ndim == 0:
        return a
    if layout == "F":
        return np.asfortranarray(a)
    if layout == "slice":
        big = np.zeros(a.shape[:-1] + (2 * a.shape[-1],), dtype=a.dtype)
        big[..., ::2] = a
        return big[..., ::2]
    if layout == "reverse":
        return np.flip(np.ascontiguousarray(np.flip(a)))
    if layout == "swap" and a.ndim >= 2:
        return np.ascontiguousarray(np.swapaxes(a, -1, -2)).swapaxes(-1, -2)
    if layout == "broadcast" and a.shape[0] > 0:
        return np.broadcast_to(a[:1], a.shape)
    return np.ascontiguousarray(a)


@st.composite
def problems(draw):
    n = draw(st.integers(1, 4))
    m = draw(st.integers(1, 6))
    batch = draw(st.sampled_from([(), (1,), (4,), (2, 3)]))

    def own():
        # a batch shape that broadcasts to `batch`
        k = draw(st.integers(0, len(batch)))
        return tuple(d if draw(st.booleans()) else 1 for d in batch[len(batch) - k :])

    dtype = lambda: draw(st.sampled_from(FLOATS * 2 + INTS))  # noqa: E731
    return dict(
        n=n,
        m=m,
        batch=batch,
        shapes=(own(), own(), own()),
        dtypes=(dtype(), dtype(), dtype()),
        layouts=tuple(draw(st.sampled_from(LAYOUTS)) for _ in range(3)),
        # G × 10^eg, yields × 10^ef, τ × 10^(eg + ef + et)
        scales=(draw(st.integers(-300, 300)), draw(st.integers(-300, 300)), draw(st.sampled_from([0, 0, 0, -20, 11, 13, 300]))),
        tau_in_range=draw(st.booleans()),
        scalar_yield=draw(st.booleans()),
        specials=draw(st.lists(st.tuples(st.integers(0, 2), st.integers(0, 10**6), st.sampled_from(SPECIAL)), max_size=3)),
        tensions=draw(st.booleans()),
        seed=draw(st.integers(0, 2**32 - 1)),
    )


def build(p):
    """The arguments of `taut.saturation` for problem `p`."""
    rng = np.random.default_rng(p["seed"])
    n, m = p["n"], p["m"]
    eg, ef, et = p["scales"]
    gd, td, fd = p["dtypes"]
    gs, ts, fs = p["shapes"]

    def cast(x, dtype):
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            return np.asarray(x).astype(dtype)

    if np.dtype(gd).kind == "f":
        G = rng.normal(size=gs + (n, m)) * 10.0**eg
    else:
        G = rng.integers(-4 if np.dtype(gd).kind == "i" else 0, 5, size=gs + (n, m))
    G = cast(G, gd)
    if np.dtype(fd).kind == "f":
        fy = rng.uniform(0.5, 5.0, size=fs + (m,)) * 10.0**ef
    else:
        fy = rng.integers(1, 6, size=fs + (m,))
    if p["scalar_yield"]:
        fy = fy.reshape(-1)[:1].reshape(())
    fy = cast(fy, fd)
    g64 = G.astype(np.float64)
    with np.errstate(all="ignore"):
        if p["tau_in_range"]:
            # τ = G t₀ point by point (batch shape: that of G and the yields)
            t0 = rng.uniform(-0.5, 1.5, size=m) * fy.astype(np.float64)
            tau = np.einsum("...ij,...j->...i", g64, t0)
        else:
            tau = rng.normal(size=ts + (n,)) * 10.0**eg * 10.0**ef
        tau = cast(tau * 10.0**et, td)
    arrays = [G, tau, fy]
    for which, index, value in p["specials"]:
        a = arrays[which]
        if a.dtype.kind == "f" and a.size:
            a = a.copy()
            with np.errstate(all="ignore"):
                a.reshape(-1)[index % a.size] = value
            arrays[which] = a
    return tuple(laid_out(a, lay, rng) for a, lay in zip(arrays, p["layouts"]))


def reference(G, tau, fy):
    """What one point's reason must be, as far as the test can tell: 2 for
    non-finite input, 5 when clearly beyond the guard's range, None when
    clearly inside it (any other reason, or a value), "either" between
    (taut scales by powers of two, within a factor 2 of the test's scale);
    and the point scaled to a largest |G| and yield of 1."""
    if not (np.isfinite(G).all() and np.isfinite(tau).all() and np.isfinite(fy).all() and (fy > 0).all()):
        return 2, None
    a = np.max(np.abs(G))
    a = a if a > 0 else 1.0
    b = np.max(fy)
    with np.errstate(all="ignore"):
        Gn = G / a
        fn = fy / b
        taun = tau / a / b
    big = np.max(np.abs(taun)) if taun.size else 0.0
    small = np.min(fn)
    if big > 1.01e12 or small < 0.49e-12:
        return 5, None
    if big < 2.4e11 and small > 1.01e-12:
        return None, (Gn, taun, fn, b)
    return "either", (Gn, taun, fn, b)


def check(args, out, metrics, tensions):
    G, tau, fy = (np.asarray(x).astype(np.float64) for x in args)
    n, m = G.shape[-2:]
    batch = np.broadcast_shapes(G.shape[:-2], tau.shape[:-1], fy.shape[:-1] if fy.ndim else ())
    assert out["reason"].shape == batch and out["reason"].dtype == np.int8
    for k in metrics:
        assert out[k].shape == batch and out[k].dtype == np.float64
    if tensions:
        assert out["t_inf"].shape == batch + (m,) and out["t_ls"].shape == batch + (m,)
    Gb = np.broadcast_to(G, batch + (n, m))
    tb = np.broadcast_to(tau, batch + (n,))
    fb = np.broadcast_to(fy, batch + (m,))
    compared = 0
    for idx in np.ndindex(*batch):
        r = int(out["reason"][idx])
        assert r in taut.REASONS, r
        values = [out[k][idx] for k in metrics] + ([out["t_inf"][idx], out["t_ls"][idx]] if tensions else [])
        want, scaled = reference(Gb[idx], tb[idx], fb[idx])
        where = (idx, Gb[idx], tb[idx], fb[idx], r)
        if want in (2, 5):
            assert r == want, where
        elif want is None:
            assert r not in (2, 5) or (r == 5 and tensions and scaled[3] > 1e290), where
        if r != 0:
            assert all(np.isnan(v).all() for v in values), where
            continue
        assert all(np.isfinite(v).all() for v in values), where
        Gn, taun, fn, b = scaled
        if "s_inf" in metrics:
            lp = linprog_s_inf(Gn, taun, fn)
            assert lp is not None, ("taut has a value, the LP is infeasible",) + where
            s = float(out["s_inf"][idx])
            assert abs(s - lp) <= 1e-7 * max(1.0, lp), (s, lp) + where
            compared += 1
            if "s_ls" in metrics:
                assert float(out["s_ls"][idx]) >= s - 1e-9 * max(1.0, s), where
        if tensions:
            # in the scaled units: G_n (t / b) = τ_n, S(t) = the values
            for key, metric in (("t_inf", "s_inf"), ("t_ls", "s_ls")):
                t = out[key][idx] / b
                scale = np.abs(Gn) @ np.abs(t) + np.abs(taun) + 1.0
                assert (np.abs(Gn @ t - taun) <= 1e-8 * scale).all(), (key,) + where
                if metric in metrics:
                    s = np.max(np.abs(2 * t / fn - 1))
                    v = float(out[metric][idx])
                    assert abs(s - v) <= 1e-8 * max(1.0, v), (key, s, v) + where
    return compared


@settings(max_examples=250, **SETTINGS)
@given(problems(), st.sampled_from([("s_inf", "s_ls"), ("s_inf",), ("s_ls",)]))
def test_saturation_is_an_error_a_reason_or_the_lp(p, metrics):
    args = build(p)
    try:
        out = taut.saturation(*args, metrics=metrics, tensions=p["tensions"])
    except (ValueError, TypeError) as e:
        raise AssertionError(f"a valid problem raised {e!r}") from e
    check(args, out, metrics, p["tensions"])


# shapes of any rank and size, dtypes that are not numbers
ANY_DTYPE = FLOATS + INTS + [np.bool_, np.complex128, np.str_, object]


@st.composite
def anything(draw):
    shapes = [tuple(draw(st.lists(st.integers(0, 4), max_size=4))) for _ in range(3)]
    return shapes, [draw(st.sampled_from(ANY_DTYPE)) for _ in range(3)], draw(st.integers(0, 2**32 - 1))


@settings(max_examples=200, **SETTINGS)
@given(anything(), st.booleans())
def test_any_shape_and_dtype_is_an_error_or_consistent(case, tensions):
    shapes, dtypes, seed = case
    rng = np.random.default_rng(seed)
    args = []
    for shape, dtype in zip(shapes, dtypes):
        x = rng.normal(size=shape) * 3
        if dtype is object:
            args.append(x.astype(object))
        else:
            with np.errstate(all="ignore"), warnings.catch_warnings():
                warnings.simplefilter("ignore")
                args.append(x.astype(dtype))
    try:
        out = taut.saturation(*args, tensions=tensions)
    except (ValueError, TypeError):
        return
    G, tau, fy = args
    for a in args:
        assert a.dtype.kind in "iufO", a.dtype
    n, m = G.shape[-2:]
    assert G.ndim >= 2 and n >= 1 and m >= 1 and tau.shape[-1] == n and (fy.ndim == 0 or fy.shape[-1] == m)
    batch = np.broadcast_shapes(G.shape[:-2], tau.shape[:-1], fy.shape[:-1] if fy.ndim else ())
    assert out["reason"].shape == batch
    for k in ("s_inf", "s_ls", "t_inf", "t_ls"):
        if k in out:
            bad = out["reason"] != 0
            assert np.isnan(out[k][bad]).all()
            assert np.isfinite(out[k][~bad]).all()
    assert set(np.unique(out["reason"])) <= set(taut.REASONS)


def test_the_properties_cover_every_outcome():
    """The problem strategy reaches values, reason 2 and reason 5 (a
    strategy that only made errors would pass the property vacuously)."""
    seen = set()
    compared = []

    @settings(max_examples=150, **SETTINGS)
    @given(problems())
    def collect(p):
        args = build(p)
        out = taut.saturation(*args, tensions=p["tensions"])
        seen.update(int(r) for r in np.ravel(out["reason"]))
        compared.append(check(args, out, ("s_inf", "s_ls"), p["tensions"]))

    collect()
    assert {0, 2, 5} <= seen, seen
    assert sum(compared) >= 100, sum(compared)
