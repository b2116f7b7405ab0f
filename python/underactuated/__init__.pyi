"""Type stubs of the package `underactuated` (the keywords of each function are the command
line's options; `help(underactuated.simulate)` lists them)."""

import os
from typing import Any, Callable, Dict, List, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

_SystemLike = Union[str, "os.PathLike[str]", "System"]
_Path = Union[str, "os.PathLike[str]"]

MODES: Tuple[str, str, str]

class UnderactuatedError(Exception):
    """An error of the command line, with its message (file, line and column of a bad
    description)."""

def names() -> List[str]:
    """The linked systems' names."""

def words(**options: Any) -> List[str]:
    """The command line's words for keyword options."""

class System:
    """A linked system by name, or a description file (interpreted, no build)."""

    def __init__(self, name_or_path: _SystemLike) -> None: ...
    @property
    def name(self) -> str: ...
    @property
    def n_active(self) -> int: ...
    @property
    def coordinates(self) -> List[str]: ...
    @property
    def parameters(self) -> Dict[str, float]: ...
    @property
    def upright(self) -> Optional[npt.NDArray[np.float64]]: ...
    @property
    def x0(self) -> Optional[npt.NDArray[np.float64]]: ...
    def with_parameters(self, **values: float) -> "System": ...
    def terms(self, q: npt.ArrayLike, qdot: npt.ArrayLike) -> Dict[str, Any]:
        """`M11 M12 M22 h1 h2 B A F E` at one state or over arrays of shape `(n, N + 1)`."""
    def drawing(self, q: npt.ArrayLike) -> Optional[Dict[str, Any]]: ...
    def linearize(self, x: npt.ArrayLike, u: Optional[npt.ArrayLike] = None) -> Dict[str, Any]: ...

class Run:
    """A simulation's results."""

    system: System
    t: npt.NDArray[np.float64]
    x: npt.NDArray[np.float64]
    u: npt.NDArray[np.float64]
    brake: npt.NDArray[np.float64]
    energy: npt.NDArray[np.float64]
    v: npt.NDArray[np.float64]
    mode: npt.NDArray[np.uint8]
    events: np.ndarray
    summary: Dict[str, Any]
    summary_json: str
    @property
    def caught(self) -> bool: ...
    @property
    def t_switch(self) -> Optional[float]: ...
    def to_html(self, path: _Path) -> int: ...
    def to_gif(self, path: _Path) -> int: ...
    def to_dir(self, path: _Path) -> None: ...
    def plot(self, ax: Any = None) -> Any: ...

def simulate(system: _SystemLike, **options: Any) -> Run:
    """`simulate` with every option of the command line as a keyword."""

class SweepResult:
    summary: Dict[str, Any]
    runs: Any
    dir: str
    def frame(self) -> Any: ...

def sweep(
    system: _SystemLike,
    over: str,
    samples: Optional[int] = None,
    *,
    progress: Union[bool, Callable[[int, int], Any]] = True,
    as_frame: bool = False,
    **options: Any,
) -> SweepResult:
    """`sweep` with every option of the command line as a keyword."""

class TuneResult:
    json: Dict[str, Any]
    gains: Optional[Dict[str, Any]]
    weights: Optional[Dict[str, Any]]
    runs: Optional[List[Dict[str, Any]]]
    snippet: Optional[str]
    gains_arg: Optional[str]
    feasible: Optional[bool]
    verdict: Optional[str]

def tune(system: _SystemLike, *, strict: bool = False, **options: Any) -> TuneResult:
    """`tune` with every option of the command line as a keyword."""

def check_gains(system: _SystemLike, **options: Any) -> Dict[str, Any]:
    """`check-gains --json` with every option of the command line as a keyword."""

class Controller:
    """The real-time controller object."""

    system: System
    last: Dict[str, Any]
    def __init__(self, system: _SystemLike, **options: Any) -> None: ...
    @property
    def n_active(self) -> int: ...
    @property
    def estimates_velocities(self) -> bool: ...
    @property
    def period(self) -> Optional[float]: ...
    def reset(self, t0: float, q: npt.ArrayLike, qdot: Optional[npt.ArrayLike] = None) -> None: ...
    def update(
        self, t: float, q: npt.ArrayLike, qdot: Optional[npt.ArrayLike] = None
    ) -> Tuple[npt.NDArray[np.float64], str]: ...
    @property
    def fault(self) -> Optional[str]: ...
    @property
    def fault_kind(self) -> Optional[str]: ...
    @property
    def t_switch(self) -> Optional[float]: ...

class Plant:
    """The simulator's plant, stepped by the caller."""

    system: System
    def __init__(self, system: _SystemLike, **options: Any) -> None: ...
    @property
    def t(self) -> float: ...
    @property
    def state(self) -> npt.NDArray[np.float64]: ...
    def set_state(self, x: npt.ArrayLike, t: float = 0.0) -> None: ...
    def step(self, dt: float, u: npt.ArrayLike) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
    def set_brake(self, on: bool) -> None: ...
    @property
    def energy(self) -> float: ...
