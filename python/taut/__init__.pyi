"""Type stubs of taut (the implementation in __init__.py documents each)."""

import os
from typing import Any, Iterable, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from ._native import Network as Network
from ._native import TautError as TautError

__version__: str

#: ``saturation(...)["reason"]`` codes (int8):
#: 0 ok; 1 tau outside range(G); 2 invalid input (non-finite G/tau, a yield
#: not finite and > 0); 3 the S∞ solver failed; 4 no value for another reason;
#: 5 beyond the numeric range taut evaluates (after scaling G and the yields
#: to a largest entry of 1: a yield below 1e-12 or |tau| above 1e12).
REASONS: Mapping[int, str]
METRICS: Tuple[str, str]
#: Largest n and m of ``saturation`` (4096).
MAX_N: int
MAX_M: int

_Path = Union[str, "os.PathLike[str]"]
_Shard = Union[None, str, Tuple[int, int]]

def network(name_or_path: _Path) -> Network: ...
def builtins() -> list[str]: ...
def saturation(
    G: npt.ArrayLike,
    tau: npt.ArrayLike,
    yields: npt.ArrayLike,
    *,
    metrics: Union[str, Sequence[str]] = ...,
    tensions: bool = False,
) -> dict[str, np.ndarray]:
    """``{"s_inf", "s_ls"}`` (shape ``B``), with ``tensions`` also ``"t_inf"``,
    ``"t_ls"`` (``B + (m,)``), and ``"reason"`` (int8, ``B``; see REASONS).
    ValueError for wrong shapes and sizes (checked before anything is
    allocated); KeyboardInterrupt on Ctrl-C."""
def evaluate(
    network: Union[Network, _Path],
    q: Optional[npt.ArrayLike] = None,
    tau: Optional[npt.ArrayLike] = None,
    *,
    fy: Optional[float] = None,
) -> dict[str, Any]: ...
def run(
    study: _Path,
    out: _Path,
    backend: str = "auto",
    shard: _Shard = None,
    progress: bool = True,
    *,
    resume: bool = False,
    threads: Optional[int] = None,
    max_points: Optional[int] = None,
    xarray: Optional[bool] = None,
) -> Any:
    """``xarray.Dataset`` (or a dict without xarray) of the finished result;
    None after a shard run."""
def merge(shards: Iterable[_Path], out: _Path, *, xarray: Optional[bool] = None) -> Any: ...
def load(out: _Path, *, xarray: Optional[bool] = None, mmap: bool = False) -> Any:
    """``xarray.Dataset``, or ``{"data_vars", "coords", "dims", "units", "attrs"}``."""
