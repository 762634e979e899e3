"""Type stubs of taut._native, the native half of taut (PyO3)."""

import os
from typing import Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

_Path = Union[str, "os.PathLike[str]"]
_Vec = Union[Sequence[float], npt.NDArray[np.float64]]

#: Largest n and m of ``saturation_batch``.
MAX_N: int
MAX_M: int

class TautError(RuntimeError):
    """An error of the taut library that is neither bad input (ValueError)
    nor a file system failure (OSError)."""

class Network:
    """A tendon network: planar chains of bars or 3-D bars, nodes and tendons."""

    @property
    def name(self) -> str: ...
    @property
    def kind(self) -> str:
        """``"planar"`` or ``"3-D"``."""
    @property
    def n(self) -> int:
        """Number of generalized coordinates."""
    @property
    def m(self) -> int:
        """Number of tendons."""
    @property
    def tendons(self) -> list[str]:
        """Tendon names, in column order of ``G``."""
    @property
    def coordinates(self) -> list[str]:
        """A name per generalized coordinate, in ``q`` order."""
    @property
    def coordinate_units(self) -> list[str]:
        """The SI unit of each entry of ``q``: ``"rad"`` (an angle) or ``"m"``
        (a length, e.g. a free bar's x, y, z)."""
    @property
    def force_units(self) -> list[str]:
        """The SI unit of each entry of ``tau``: ``"Nm"`` or ``"N"``."""
    @property
    def yields(self) -> npt.NDArray[np.float64]:
        """Yield force of each tendon (N), shape ``(m,)``."""
    @property
    def default_q(self) -> npt.NDArray[np.float64]:
        """Zeros (planar) or the home pose (3-D), shape ``(n,)``."""
    def with_yield(self, fy: float) -> "Network":
        """A copy with every tendon's yield force set to ``fy`` (> 0)."""
    def coupling(self, q: Optional[_Vec] = None) -> npt.NDArray[np.float64]:
        """``G(q)``, shape ``(n, m)``; ``q`` defaults to ``default_q``."""
    def evaluate_json(self, q: Optional[_Vec], tau: _Vec, fy: Optional[float] = None) -> str:
        """``taut eval --json`` as text (``taut.evaluate`` parses it)."""
    def draw(
        self,
        q: Optional[_Vec] = None,
        tau: Optional[_Vec] = None,
        path: Optional[_Path] = None,
        width: int = 900,
        height: int = 720,
    ) -> str:
        """Draws to ``path`` (.png or .svg, required); tendons coloured by
        their S∞-optimal tensions when ``tau`` is given. Returns the path."""
    def to_toml(self) -> str:
        """The network as TOML text."""

def network(spec: str) -> Network: ...
def builtins() -> list[str]: ...
def saturation_batch(
    g: npt.NDArray[np.float64],
    tau: npt.NDArray[np.float64],
    fy: npt.NDArray[np.float64],
    s_inf: bool = True,
    s_ls: bool = True,
    tensions: bool = False,
) -> dict[str, np.ndarray]:
    """``g`` (N|1, n, m), ``tau`` (N|1, n), ``fy`` (N|1, m), C-contiguous
    float64; flat outputs (``taut.saturation`` reshapes them); reason codes
    0–5 (``taut.REASONS``). Runs on a worker thread: Ctrl-C stops it
    (KeyboardInterrupt)."""
def run(
    study: str,
    out: str,
    backend: str = "auto",
    shard: Optional[Tuple[int, int]] = None,
    progress: bool = True,
    resume: bool = False,
    threads: Optional[int] = None,
    max_points: Optional[int] = None,
) -> bool:
    """Whether the result is complete (False after a shard run). Ctrl-C
    stops the run before its next chunk (KeyboardInterrupt); ``resume=True``
    completes the directory."""
def merge(dirs: Sequence[str], out: str) -> None: ...
def version() -> str: ...
