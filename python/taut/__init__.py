"""taut in Python: percent saturation of tendon-driven robots.

The engine is the taut Rust library (``taut._native``); this module settles
shapes and dtypes, and reads results with NumPy (and xarray when installed).

- :func:`network` — a built-in plant or a network TOML file, planar or 3-D:
  ``n``, ``m``, ``tendons``, ``coordinates``, ``coupling(q)`` → ``G``,
  ``draw(q, tau, path=...)``.
- :func:`saturation` — ``S∞`` and ``S₂`` (and the tensions that reach them)
  of batches of coupling matrices and torques, in parallel, GIL released.
- :func:`evaluate` — one configuration and torque, the keys of
  ``taut eval --json``.
- :func:`run`, :func:`merge`, :func:`load` — studies into result directories
  and back as an ``xarray.Dataset`` (or a dict of NumPy arrays).

Errors: bad input raises ``ValueError``, file system failures ``OSError``
(``FileNotFoundError`` …), everything else :class:`TautError` (a
``RuntimeError``); the message is the library's.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any, Iterable, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _native
from ._native import Network, TautError

__all__ = [
    "Network",
    "TautError",
    "REASONS",
    "MAX_N",
    "MAX_M",
    "builtins",
    "evaluate",
    "load",
    "merge",
    "network",
    "run",
    "saturation",
    "__version__",
]

__version__: str = _native.version()

#: The codes of ``saturation(...)["reason"]`` (int8), and what each means.
REASONS: Mapping[int, str] = {
    0: "ok",
    1: "tau is outside range(G): no tension vector produces it",
    2: "invalid input: a non-finite entry of G or tau, or a yield that is not finite and > 0",
    3: "the S∞ solver failed (numerical trouble)",
    4: "no value for another reason (degenerate or unsupported)",
    5: (
        "beyond the numeric range taut evaluates: with G and the yields scaled to a largest entry of 1, "
        "a yield below 1e-12 or |tau| above 1e12 (or a tension that overflows when scaled back)"
    ),
}

#: Largest ``n`` and ``m`` of ``saturation`` (a point's work arrays are
#: ``n × n`` and ``m × m``).
MAX_N: int = _native.MAX_N
MAX_M: int = _native.MAX_M

METRICS = ("s_inf", "s_ls")

PathLike = Union[str, "os.PathLike[str]"]


def network(name_or_path: PathLike, cable_set: Optional[str] = None) -> Network:
    """A network: a built-in name (``taut.builtins()``), a TOML file path, or
    a CASPR model (a folder holding ``NAME_bodies.xml`` and
    ``NAME_cables.xml``, or the bodies file) with its cable set
    ``cable_set`` (default: the cables file's default).

    Planar (``[[chains]]``) and 3-D (``[[bars]]``) files alike. Raises
    ``ValueError`` for an unknown name or an invalid file (a CASPR file's
    message names the file, the element and the line), ``OSError`` when the
    file cannot be read.
    """
    return _native.network(os.fspath(name_or_path), cable_set)


def builtins() -> list:
    """The names of the built-in networks."""
    return _native.builtins()


def _real(x: Any, name: str) -> np.ndarray:
    """``x`` as an array of real numbers, not yet converted (integers and
    floats of any width; an object array converts to float64), or
    ValueError naming ``name``. Its shape can be checked before
    :func:`_float64` copies anything."""
    a = np.asarray(x)
    if a.dtype.kind in "iuf":
        return a
    if a.dtype.kind == "O":
        try:
            return np.asarray(x, dtype=np.float64)
        except (TypeError, ValueError):
            pass
    raise ValueError(f"{name} must be real numbers (float64 or convertible); got dtype {a.dtype}")


def _float64(a: np.ndarray) -> np.ndarray:
    return a.astype(np.float64, copy=False)


_MEMORY: Optional[int] = None


def _memory() -> int:
    """This machine's physical memory in bytes (64 GiB when unknown)."""
    global _MEMORY
    if _MEMORY is None:
        try:
            _MEMORY = int(os.sysconf("SC_PAGE_SIZE")) * int(os.sysconf("SC_PHYS_PAGES"))
        except (AttributeError, ValueError, OSError):
            _MEMORY = 0
        if _MEMORY <= 0:
            _MEMORY = 64 << 30
    return _MEMORY


def _copy_bytes(a: np.ndarray, batch: Tuple[int, ...], core: Tuple[int, ...]) -> int:
    """At most how many bytes converting ``a`` to float64 and :func:`_flat`
    allocate."""
    size = math.prod(a.shape)
    own = a.shape[: a.ndim - len(core)]
    need = 0 if a.dtype == np.float64 else 8 * size
    if own == batch:
        if need or not a.flags.c_contiguous:
            need += 8 * size
    elif math.prod(own) != 1:
        need += 8 * math.prod(batch) * math.prod(core)
    return need

def _flat(a: np.ndarray, batch: Tuple[int, ...], core: Tuple[int, ...]) -> np.ndarray:
    """``a`` (batch shape broadcastable to ``batch``) as a C-contiguous
    ``(1 or N, *core)`` array: no copy when it already has the full batch
    shape or a single point."""
    own = a.shape[: a.ndim - len(core)]
    if own == batch:
        return np.ascontiguousarray(a.reshape((-1,) + core))
    if int(np.prod(own, dtype=np.int64)) == 1:
        return np.ascontiguousarray(a.reshape((1,) + core))
    return np.ascontiguousarray(np.broadcast_to(a, batch + core).reshape((-1,) + core))


def saturation(
    G: Any,
    tau: Any,
    yields: Any,
    *,
    metrics: Union[str, Sequence[str]] = METRICS,
    tensions: bool = False,
) -> dict:
    """``S∞`` and ``S₂`` of coupling matrices ``G`` and torques ``tau``.

    ``S(t) = max_i |2 t_i / f_y,i − 1|``; ``S∞ = min { S(t) : G t = τ }`` is the
    percent saturation (``S∞ < 1``: some tension vector keeps every tendon
    taut and below yield), ``S₂ = S(t₂)`` that of the least-squares tensions
    ``t₂ = t_d + G⁺(τ − G t_d)``, ``t_d = f_y / 2`` (docs/MATH.md §2–§5).

    Parameters
    ----------
    G : array_like, shape ``(..., n, m)``
        Coupling matrices (``τ = G t``), float64 or convertible.
    tau : array_like, shape ``(..., n)``
        Generalized forces, one per matrix.
    yields : float or array_like, shape ``(..., m)``
        Yield force of each tendon (> 0).
    metrics : sequence of ``"s_inf"``, ``"s_ls"``
        Which values to compute.
    tensions : bool
        Also return ``t_inf`` (the tensions reaching ``S∞``) and ``t_ls``
        (``t₂``), each of shape ``(..., m)``. Takes the path of ``taut eval``
        (values equal to the default path's to ~1e-12, several times slower).

    The leading axes of ``G``, ``tau`` and ``yields`` broadcast against each
    other (NumPy rules) to the batch shape ``B``. Points run in parallel on
    all cores with the GIL released.

    Returns
    -------
    dict
        ``"s_inf"``, ``"s_ls"`` (those asked for) of shape ``B``, float64;
        with ``tensions``, ``"t_inf"`` and ``"t_ls"`` of shape ``B + (m,)``;
        ``"reason"`` of shape ``B``, int8: 0 where the point has values, else
        why it has none (its values are NaN):

        - 0: ok
        - 1: ``tau`` is outside ``range(G)`` (rank-deficient ``G``)
        - 2: invalid input (non-finite ``G``/``tau``, a yield not finite and > 0)
        - 3: the ``S∞`` solver failed (numerical trouble)
        - 4: no value for another reason
        - 5: beyond the numeric range taut evaluates (below)

        (``taut.REASONS`` maps the codes to these texts.)

    Each point is scaled by exact powers of two before it is evaluated:
    ``G`` and the yields to a largest entry in ``[1, 2)``, ``tau`` with
    them (``S∞`` and ``S₂`` do not change, the tensions scale back). So a
    problem in any units evaluates as in well-chosen ones, and scaling ``G``
    and ``tau`` together, or the yields and ``tau`` together, by a power of
    two gives the same bits. The scaled point must then pass the command
    line's number guard (``taut.numeric``): every yield at least 1e-12 (of
    the largest) and ``|tau|`` at most 1e12 (about ``1e12 · max|G| · max
    f_y``), else reason 5 — never a value out of range flagged ok.

    Raises
    ------
    ValueError
        Wrong shapes (the message names the expected shape), shapes that do
        not broadcast, non-real dtypes, unknown metrics; ``n`` or ``m``
        above ``MAX_N``, ``MAX_M`` (4096), or a batch whose outputs and input
        copies would not fit in this machine's memory (checked before
        anything is converted or allocated; the message names the shape).
    KeyboardInterrupt
        Ctrl-C stops a batch within a point's time (its results are lost).
    """
    if isinstance(metrics, str):
        metrics = (metrics,)
    metrics = tuple(metrics)
    unknown = [x for x in metrics if x not in METRICS]
    if unknown:
        raise ValueError(f"unknown metric {unknown[0]!r}; metrics are {', '.join(METRICS)}")
    # shapes and sizes first: nothing is converted or copied before they pass
    G = _real(G, "G")
    tau = _real(tau, "tau")
    yields = _real(yields, "yields")
    if G.ndim < 2:
        raise ValueError(f"G must have shape (..., n, m); got {G.shape}")
    n, m = G.shape[-2:]
    if n == 0 or m == 0:
        raise ValueError(f"G must have shape (..., n, m) with n, m >= 1; got {G.shape}")
    if n > MAX_N or m > MAX_M:
        raise ValueError(
            f"G has shape {G.shape}: n = {n} generalized forces and m = {m} tendons; "
            f"taut.saturation takes n <= {MAX_N} and m <= {MAX_M}"
        )
    if tau.ndim < 1 or tau.shape[-1] != n:
        raise ValueError(f"tau must have shape (..., n) = (..., {n}) for G of shape {G.shape}; got {tau.shape}")
    if yields.ndim == 0:
        yields = np.broadcast_to(yields, (m,))
    elif yields.shape[-1] != m:
        raise ValueError(
            f"yields must be a scalar or have shape (..., m) = (..., {m}) for G of shape {G.shape}; got {yields.shape}"
        )
    try:
        batch = np.broadcast_shapes(G.shape[:-2], tau.shape[:-1], yields.shape[:-1])
    except ValueError:
        raise ValueError(
            f"the leading axes of G {G.shape[:-2]}, tau {tau.shape[:-1]} and yields {yields.shape[:-1]} do not broadcast"
        ) from None
    batch = tuple(batch)
    points = math.prod(batch)
    need = points * (2 * 8 + 1) + (2 * 8 * points * m if tensions else 0)
    need += _copy_bytes(G, batch, (n, m)) + _copy_bytes(tau, batch, (n,)) + _copy_bytes(yields, batch, (m,))
    if need > _memory():
        raise ValueError(
            f"the batch of shape {batch} (G {G.shape}, tau {tau.shape}, yields {yields.shape}) would need "
            f"{need / 2**30:.1f} GiB for its results and input copies, more than this machine's "
            f"{_memory() / 2**30:.1f} GiB of memory; evaluate it in parts"
        )
    G, tau, yields = _float64(G), _float64(tau), _float64(yields)
    if points == 0:
        out = {k: np.empty(batch) for k in metrics}
        if tensions:
            out["t_inf"] = np.empty(batch + (m,))
            out["t_ls"] = np.empty(batch + (m,))
        out["reason"] = np.empty(batch, dtype=np.int8)
        return out
    raw = _native.saturation_batch(
        _flat(G, batch, (n, m)),
        _flat(tau, batch, (n,)),
        _flat(yields, batch, (m,)),
        "s_inf" in metrics,
        "s_ls" in metrics,
        bool(tensions),
    )
    out = {}
    for k in metrics:
        out[k] = raw[k].reshape(batch)
    if tensions:
        out["t_inf"] = raw["t_inf"].reshape(batch + (m,))
        out["t_ls"] = raw["t_ls"].reshape(batch + (m,))
    out["reason"] = raw["reason"].reshape(batch)
    return out


def _vector(x: Any, name: str, n: int, what: str) -> list:
    """``x`` as a list of ``n`` floats; its shape is checked before it is
    converted (a wrong length names ``what`` of the network)."""
    a = _real(x, name)
    if a.ndim != 1:
        raise ValueError(f"{name} must have shape (n,) = ({n},); got {a.shape}")
    if a.shape[0] != n:
        raise ValueError(f"{'configuration' if name == 'q' else name} has {a.shape[0]} entries, {what}")
    return [float(v) for v in _float64(a)]


def evaluate(
    network: Union[Network, PathLike],
    q: Any = None,
    tau: Any = None,
    *,
    fy: Optional[float] = None,
) -> dict:
    """One configuration and torque, as ``taut eval NETWORK --q Q --tau TAU --json``.

    ``network`` is a :class:`Network` or what :func:`network` takes; ``q``
    defaults to the network's default configuration (zeros for a planar
    network, the home pose of a 3-D one), ``tau`` to zeros; ``fy`` sets every
    tendon's yield force.

    Returns a dict with the keys of ``taut eval --json``: ``network``, ``q``,
    ``tau``, ``fy``, ``G`` (``(n, m)`` array, or None when ``G(q)`` is
    degenerate), ``rank``, ``s_inf``, ``s_ls``, ``t_inf``, ``t_ls``,
    ``margin``, ``feasible`` and ``infeasible`` (None, or why there is no
    value; then the values are None); a 3-D network adds ``nullspace_dim``
    and ``solver``, a CASPR model ``nullspace_dim``, ``solver`` and
    ``f_min`` (its cables' ranges are ``[f_min, fy]``). Vectors are NumPy
    arrays.
    """
    net = network if isinstance(network, Network) else _native.network(os.fspath(network))
    qv = None if q is None else _vector(q, "q", net.n, f"network `{net.name}` has {net.n} coordinates")
    tv = [0.0] * net.n if tau is None else _vector(tau, "tau", net.n, f"network `{net.name}` has {net.n} generalized forces")
    d = json.loads(net.evaluate_json(qv, tv, fy))
    for k in ("q", "tau", "fy", "f_min", "t_inf", "t_ls"):
        if d.get(k) is not None:
            d[k] = np.asarray(d[k], dtype=np.float64)
    if d.get("G") is not None:
        d["G"] = np.asarray(d["G"], dtype=np.float64).reshape(net.n, net.m)
    return d


def _shard(shard: Any) -> Optional[Tuple[int, int]]:
    if shard is None:
        return None
    if isinstance(shard, str):
        parts = shard.split("/")
        try:
            k, n = (int(p) for p in parts)
        except ValueError:
            raise ValueError(f"shard must be 'K/N' or (K, N); got {shard!r}") from None
    else:
        try:
            k, n = (int(p) for p in shard)
        except (TypeError, ValueError):
            raise ValueError(f"shard must be 'K/N' or (K, N); got {shard!r}") from None
    if not 1 <= k <= n:
        raise ValueError(f"shard {k}/{n}: K must be in 1..=N")
    return (k, n)


def run(
    study: PathLike,
    out: PathLike,
    backend: str = "auto",
    shard: Any = None,
    progress: bool = True,
    *,
    resume: bool = False,
    threads: Optional[int] = None,
    max_points: Optional[int] = None,
    xarray: Optional[bool] = None,
):
    """``taut run STUDY --out OUT``: a study file into a result directory.

    ``backend``: ``"auto"`` (a hardware GPU when one is found and the study
    fits the kernel, else the CPU), ``"cpu"`` (f64 on all cores) or ``"gpu"``.
    ``shard``: ``"K/N"`` or ``(K, N)`` runs only shard K of N into ``out``;
    join the shard directories with :func:`merge`. ``progress``: progress
    lines on stderr. ``resume``: continue a partial run in ``out``.

    The study's ``[[plot]]`` figures and ranking are written as by the
    command line. Returns :func:`load` of the finished result, or None after
    a shard run (the result is complete only once merged).

    Ctrl-C raises ``KeyboardInterrupt`` within about a chunk's time: the
    chunks finished by then stay written and journaled (no manifest), and
    ``resume=True`` completes the result to the bytes of an uninterrupted run.
    """
    complete = _native.run(
        os.fspath(study),
        os.fspath(out),
        backend,
        _shard(shard),
        bool(progress),
        bool(resume),
        threads,
        max_points,
    )
    return load(out, xarray=xarray) if complete else None


def merge(shards: Iterable[PathLike], out: PathLike, *, xarray: Optional[bool] = None):
    """``taut merge SHARDS... --out OUT``: joins the directories of sharded
    runs into one result (byte-identical to an unsharded run's fields);
    returns :func:`load` of it."""
    _native.merge([os.fspath(s) for s in shards], os.fspath(out))
    return load(out, xarray=xarray)


def _has_xarray() -> bool:
    try:
        import xarray  # noqa: F401
    except ImportError:
        return False
    return True


def load(out: PathLike, *, xarray: Optional[bool] = None, mmap: bool = False):
    """A finished result directory (of ``taut run`` or :func:`run`, merged
    if sharded) as an ``xarray.Dataset``.

    Fields (``<metric>.npy``, read with ``np.load``) are the data variables,
    with the manifest's axes as their dimensions; each axis's values are its
    coordinate (the ``network`` axis: the network names), with ``units`` and
    ``bind`` attributes. The manifest's scalar entries are attributes, and
    the whole manifest is ``attrs["manifest"]`` as JSON text. ``NaN`` marks
    points without a value (infeasible).

    ``xarray=None`` uses xarray when it is importable; ``xarray=False`` (or
    xarray not installed) returns a dict instead::

        {"data_vars": {name: ndarray}, "coords": {axis: ndarray},
         "dims": {name: (axis, ...)}, "units": {axis: unit},
         "attrs": manifest (dict)}

    ``mmap``: memory-map the fields (``np.load(mmap_mode="r")``) instead of
    reading them.
    """
    d = Path(os.fspath(out))
    mpath = d / "manifest.json"
    if not mpath.is_file():
        hint = (
            " (a shard run: join the shards with taut.merge first)"
            if any(d.glob("shard-*-of-*.json"))
            else ""
        )
        raise FileNotFoundError(f"{d} has no manifest.json: not a finished taut result{hint}")
    try:
        manifest = json.loads(mpath.read_text())
        axes = manifest["axes"]
        fields = manifest["fields"]
    except (ValueError, KeyError) as e:
        raise TautError(f"{mpath} is not a taut manifest: {e}") from None
    coords = {}
    units = {}
    for ax in axes:
        name = ax["name"]
        labels = ax.get("labels")
        coords[name] = np.asarray(labels) if labels else np.asarray(ax["values"], dtype=np.float64)
        units[name] = ax.get("unit", "")
    data = {}
    dims = {}
    for f in fields:
        arr = np.load(d / f["file"], mmap_mode="r" if mmap else None, allow_pickle=False)
        if list(arr.shape) != list(f["shape"]):
            raise TautError(f"{d / f['file']} has shape {arr.shape}, the manifest says {tuple(f['shape'])}")
        data[f["name"]] = arr
        dims[f["name"]] = tuple(f["axes"])
    use_xr = _has_xarray() if xarray is None else bool(xarray)
    if not use_xr:
        return {"data_vars": data, "coords": coords, "dims": dims, "units": units, "attrs": manifest}
    import xarray as xr

    ax_by_name = {a["name"]: a for a in axes}
    xcoords = {}
    for name, vals in coords.items():
        a = ax_by_name[name]
        attrs = {"units": a.get("unit", ""), "bind": a.get("bind", "")}
        xcoords[name] = xr.Variable((name,), vals, attrs)
        if a.get("labels"):
            xcoords[name + "_index"] = xr.Variable((name,), np.asarray(a["values"], dtype=np.float64))
    data_vars = {}
    for f in fields:
        data_vars[f["name"]] = xr.Variable(
            dims[f["name"]],
            data[f["name"]],
            {"units": "1", "infeasible": int(f.get("infeasible", 0)), "file": f["file"]},
        )
    attrs = {k: v for k, v in manifest.items() if isinstance(v, (str, int, float)) and not isinstance(v, bool)}
    attrs["networks"] = ", ".join(manifest.get("networks", []))
    attrs["manifest"] = json.dumps(manifest)
    attrs["path"] = str(d)
    return xr.Dataset(data_vars, coords=xcoords, attrs=attrs)
