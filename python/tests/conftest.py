"""Shared helpers of the Python tests: the LP reference and paths."""

from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]


def linprog_s_inf(G, tau, fy):
    """S∞ = min max_i |2 t_i / f_i − 1| subject to G t = τ, by
    scipy.optimize.linprog (HiGHS); None when infeasible (τ ∉ range G)."""
    from scipy.optimize import linprog

    n, m = G.shape
    # variables (t_1..t_m, s): minimise s
    c = np.zeros(m + 1)
    c[-1] = 1.0
    d = np.diag(2.0 / fy)
    ones = np.ones((m, 1))
    a_ub = np.block([[d, -ones], [-d, -ones]])
    b_ub = np.concatenate([np.ones(m), -np.ones(m)])
    a_eq = np.hstack([G, np.zeros((n, 1))])
    res = linprog(
        c,
        A_ub=a_ub,
        b_ub=b_ub,
        A_eq=a_eq,
        b_eq=tau,
        bounds=[(None, None)] * m + [(0, None)],
        method="highs",
    )
    if res.status == 2:
        return None
    assert res.status == 0, res.message
    return res.fun


@pytest.fixture
def rng():
    return np.random.default_rng(20240519)
