"""taut.saturation against scipy's HiGHS LP and pycapacity's
hyperplane-shifting polytope, on random Plant-1-shaped (4 × 6) coupling
matrices with one torque each.

Needs (not dependencies of taut; install them for the bench)::

    pip install ./python scipy pycapacity
    python python/bench/bench_saturation.py [--points 1000000] [--lp 300] [--polytope 300]

Prints the time per point of each and the ratios, all from this one run.

- taut: ``taut.saturation(G, tau, fy, metrics=("s_inf",))`` on all points
  (all cores, GIL released), and with the default metrics (S∞ and S₂);
- linprog: ``scipy.optimize.linprog(method="highs")`` of the same S∞ LP
  (``min s`` s.t. ``G t = τ``, ``−s ≤ 2 t_i / f_y − 1 ≤ s``), one call per point,
  on a subsample; its values are checked against taut's;
- pycapacity: ``pycapacity.algorithms.hyper_plane_shift_method(G, 0, f_y)``,
  the H-representation of the torque polytope ``{G t : 0 ≤ t ≤ f_y}``, one
  call per geometry, on a subsample; ``τ`` inside it must agree with
  ``S∞ ≤ 1``.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np


def lp_s_inf(G, tau, fy):
    from scipy.optimize import linprog

    n, m = G.shape
    c = np.zeros(m + 1)
    c[-1] = 1.0
    d = np.diag(2.0 / fy)
    ones = np.ones((m, 1))
    res = linprog(
        c,
        A_ub=np.block([[d, -ones], [-d, -ones]]),
        b_ub=np.concatenate([np.ones(m), -np.ones(m)]),
        A_eq=np.hstack([G, np.zeros((n, 1))]),
        b_eq=tau,
        bounds=[(None, None)] * m + [(0, None)],
        method="highs",
    )
    return res.fun if res.status == 0 else np.nan


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--points", type=int, default=1_000_000)
    p.add_argument("--lp", type=int, default=300, help="points solved by linprog")
    p.add_argument("--polytope", type=int, default=300, help="geometries given to pycapacity")
    p.add_argument("--seed", type=int, default=1)
    a = p.parse_args()

    import taut

    rng = np.random.default_rng(a.seed)
    n, m, fy = 4, 6, 100.0
    # Plant-1-shaped: G entries of moment-arm size (0.1 m), torques of a few N·m
    G = 0.1 * rng.normal(size=(a.points, n, m))
    tau = rng.uniform(-3.0, 3.0, size=(a.points, n))
    yields = np.full(m, fy)

    taut.saturation(G[:1000], tau[:1000], yields)  # warm up (thread pool, pages)
    t0 = time.perf_counter()
    r = taut.saturation(G, tau, yields, metrics=("s_inf",))
    t_taut = (time.perf_counter() - t0) / a.points
    t0 = time.perf_counter()
    both = taut.saturation(G, tau, yields)
    t_both = (time.perf_counter() - t0) / a.points
    assert np.array_equal(both["s_inf"], r["s_inf"], equal_nan=True)
    s = r["s_inf"]

    lp_idx = rng.choice(a.points, size=min(a.lp, a.points), replace=False)
    t0 = time.perf_counter()
    lp = np.array([lp_s_inf(G[k], tau[k], yields) for k in lp_idx])
    t_lp = (time.perf_counter() - t0) / len(lp_idx)
    lp_err = float(np.nanmax(np.abs(lp - s[lp_idx])))

    t_poly = None
    agree = None
    try:
        from pycapacity.algorithms import hyper_plane_shift_method
    except ImportError:
        hyper_plane_shift_method = None
    if hyper_plane_shift_method is not None and a.polytope > 0:
        poly_idx = rng.choice(a.points, size=min(a.polytope, a.points), replace=False)
        lo, hi = np.zeros(m), yields
        t0 = time.perf_counter()
        polys = [hyper_plane_shift_method(G[k], lo, hi) for k in poly_idx]
        t_poly = (time.perf_counter() - t0) / len(poly_idx)
        inside = np.array([np.max(np.asarray(H) @ tau[k] - np.asarray(d).ravel()) <= 0 for (H, d), k in zip(polys, poly_idx)])
        sk = s[poly_idx]
        clear = np.abs(sk - 1.0) > 1e-6
        agree = (int(np.sum(inside[clear] == (sk[clear] <= 1.0))), int(np.sum(clear)))

    print(f"points {a.points:,} random 4×6 G, one τ each; {os.cpu_count()} CPUs, taut {taut.__version__}")
    print(f"taut.saturation S∞        {t_taut * 1e9:10.1f} ns/point  ({a.points / (t_taut * a.points):.3e} points/s)")
    print(f"taut.saturation S∞ + S₂   {t_both * 1e9:10.1f} ns/point")
    print(f"linprog (HiGHS)           {t_lp * 1e9:10.1f} ns/point  on {len(lp_idx)} points; max |Δ S∞| = {lp_err:.2e}")
    print(f"  ratio linprog / taut    {t_lp / t_taut:10.3g}×  (target ≥ 1e5)")
    if t_poly is not None:
        print(f"pycapacity HPSM polytope  {t_poly * 1e9:10.1f} ns/geometry on {a.polytope} geometries; τ ∈ P ⇔ S∞ ≤ 1 on {agree[0]}/{agree[1]}")
        print(f"  ratio pycapacity / taut {t_poly / t_taut:10.3g}×  (target ≥ 100)")
    else:
        print("pycapacity not installed: pip install pycapacity")


if __name__ == "__main__":
    main()
