"""Energy-level-set control of underactuated mechanical systems, from Python.

A thin layer over the ``underactuated`` command line, built into this package as a Rust
extension (``underactuated._native``): every keyword of :func:`simulate`, :func:`sweep`,
:func:`tune`, :func:`check_gains`, :class:`Controller` and :class:`Plant` is the command
line's option of the same name (``torque_limit=0.3`` is ``--torque-limit 0.3``, ``True``
a flag), parsed and checked by the command line itself, so the results are the command
line's (``Run.summary`` is the object ``simulate --json`` prints) and so are the errors
(:class:`UnderactuatedError`, with the file, line and column of a bad description).

>>> import underactuated as ua
>>> run = ua.simulate("rotary-pendulum", torque_limit=0.3)   # doctest: +SKIP
>>> run.caught, run.t_switch                                  # doctest: +SKIP
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import tempfile
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _native
from ._native import UnderactuatedError, names

__all__ = [
    "System",
    "Run",
    "SweepResult",
    "TuneResult",
    "Controller",
    "Plant",
    "UnderactuatedError",
    "simulate",
    "sweep",
    "tune",
    "check_gains",
    "names",
    "words",
]

#: The modes of :attr:`Run.mode`, by code.
MODES = ("swing", "braking", "caught")


def _number(v: Any) -> str:
    """A number as the command line reads it back to the same float (shortest repr)."""
    if isinstance(v, (bool, np.bool_)):
        raise TypeError(f"expected a number, got {v!r}")
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    return repr(float(v))


def _value(key: str, v: Any) -> str:
    if isinstance(v, str):
        return v
    if isinstance(v, os.PathLike):
        return os.fspath(v)
    if isinstance(v, Mapping):
        # gains={"kp": [70, 70], "ke": 2.2} -> "kp=70,70 ke=2.2"; rig={"rate": 1000} likewise.
        items = []
        for k, x in v.items():
            if isinstance(x, (bool, np.bool_)):
                items.append(f"{k}={'on' if x else 'off'}")
            elif isinstance(x, str):
                items.append(f"{k}={x}")
            else:
                items.append(f"{k}={_value(key, x)}")
        return " ".join(items)
    if isinstance(v, (list, tuple, np.ndarray)):
        return ",".join(_number(x) if not isinstance(x, str) else x for x in np.ravel(v).tolist())
    return _number(v)


def words(**options: Any) -> List[str]:
    """The command line's words for keyword options.

    ``name=value`` becomes ``--name=value`` with underscores as dashes; ``True`` a flag,
    ``False`` and ``None`` nothing; lists, tuples and arrays comma-separated; a dict
    ``key=value`` items separated by spaces (``gains={"kp": [70, 70]}``); floats in their
    shortest form, which reads back to the same float.

    >>> words(torque_limit=0.3, rig="rate=1000 encoder=2048", no_rollout=True)
    ['--torque-limit=0.3', '--rig=rate=1000 encoder=2048', '--no-rollout']
    """
    out: List[str] = []
    for k, v in options.items():
        flag = "--" + k.replace("_", "-")
        if v is None or v is False:
            continue
        if v is True:
            out.append(flag)
        else:
            out.append(f"{flag}={_value(k, v)}")
    return out


class System:
    """A linked system by name (:func:`names`), or a description file (``.toml``, ``[urdf]``
    ones too) run through the interpreted model with no build.

    Attributes: ``name``, ``n_active``, ``coordinates`` (active then passive),
    ``parameters`` (dict), ``upright`` (``q1.., q2``), ``x0`` (the description's initial
    state, else the hanging start the command line uses).
    """

    __slots__ = ("_s",)

    def __init__(self, name_or_path: Union[str, "os.PathLike[str]", "System"]) -> None:
        if isinstance(name_or_path, System):
            self._s = name_or_path._s
        elif isinstance(name_or_path, _native.System):
            self._s = name_or_path
        else:
            self._s = _native.System(os.fspath(name_or_path))

    @property
    def name(self) -> str:
        """The system's name."""
        return self._s.name

    @property
    def n_active(self) -> int:
        """Number of active coordinates ``N``."""
        return self._s.n_active

    @property
    def coordinates(self) -> List[str]:
        """The coordinates' names: the active ones, then the passive one."""
        return list(self._s.coordinates)

    @property
    def parameters(self) -> Dict[str, float]:
        """The physical parameters' values, by name, in the description's order."""
        return dict(self._s._parameters())

    @property
    def upright(self) -> Optional[np.ndarray]:
        """The upright equilibrium ``q1.., q2`` (None without a ``[control]`` table)."""
        u = self._s._upright()
        return None if u is None else np.array(u)

    @property
    def x0(self) -> Optional[np.ndarray]:
        """The initial state ``q1.., q2, q1dot.., q2dot`` the command line starts from."""
        x = self._s._x0()
        return None if x is None else np.array(x)

    def with_parameters(self, **values: float) -> "System":
        """The same system with some parameters changed (by name)."""
        p = self.parameters
        unknown = [k for k in values if k not in p]
        if unknown:
            raise UnderactuatedError(
                f"{self.name}: unknown parameter(s) {', '.join(unknown)}; known: {', '.join(p)}"
            )
        p.update({k: float(v) for k, v in values.items()})
        return System(self._s._with_parameters(list(p.values())))

    def terms(self, q: Any, qdot: Any) -> Dict[str, Any]:
        """``M11 M12 M22 h1 h2 B A F E`` at one state (``q``, ``qdot`` of ``N + 1`` values
        each) or at many (arrays of shape ``(n, N + 1)``): a dict of float64 arrays, with a
        leading axis of ``n`` for many states (``M11`` and ``B`` ``(n, N, N)``, ``M12``, ``h1``,
        ``A`` ``(n, N)``, the rest ``(n,)``); floats for the scalars of one state.

        Evaluated in Rust with the GIL released (for 64 states or more), four states at a
        time through the generated four-state kernel.
        """
        w = self.n_active + 1
        qa = np.ascontiguousarray(q, dtype=np.float64)
        qda = np.ascontiguousarray(qdot, dtype=np.float64)
        single = qa.ndim == 1
        if qa.shape != qda.shape:
            raise UnderactuatedError(f"q has shape {qa.shape} and qdot {qda.shape}")
        if qa.ndim not in (1, 2) or qa.shape[-1] != w:
            raise UnderactuatedError(
                f"q, qdot: expected shape ({w},) or (n, {w}) "
                f"({', '.join(self.coordinates)}), got {qa.shape}"
            )
        if single:
            return self._s._terms1(qa, qda)
        d = self._s._terms(qa, qda)
        n, k = qa.shape[0], w - 1
        shapes = {"M11": (k, k), "B": (k, k), "M12": (k,), "h1": (k,), "A": (k,)}
        return {name: a.reshape((n,) + shapes.get(name, ())) for name, a in d.items()}

    def drawing(self, q: Any) -> Optional[Dict[str, Any]]:
        """The mechanism's drawing at the configuration ``q`` (``q1.., q2``) or at many
        (``(n, N + 1)``): ``points`` (``(m, 3)``, or ``(n, m, 3)``; metres, the description's
        world frame), ``names`` of the points, ``segments`` (pairs of point indices),
        ``dim`` (2 planar, 3 spatial); None when the system has no drawing."""
        w = self.n_active + 1
        qa = np.ascontiguousarray(q, dtype=np.float64)
        single = qa.ndim == 1
        if qa.ndim not in (1, 2) or qa.shape[-1] != w:
            raise UnderactuatedError(f"q: expected shape ({w},) or (n, {w}), got {qa.shape}")
        d = self._s._draw(qa.reshape(-1, w))
        if d is None:
            return None
        dim, names_, segments, flat = d
        pts = np.array(flat).reshape(-1, len(names_), 3)
        return {
            "dim": dim,
            "names": list(names_),
            "segments": [tuple(s) for s in segments],
            "points": pts[0] if single else pts,
        }

    def linearize(self, x: Any, u: Any = None) -> Dict[str, Any]:
        """Jacobians of the open-loop accelerations at the state ``x`` (``2N + 2``) and input
        ``u`` (default zero): ``q1dd``, ``q2dd``, ``dq1dd_dq1`` ... ``dq2dd_du`` (arrays,
        floats for the scalars), and ``A``, ``B``: the state-space matrices of
        ``d/dt dx = A dx + B du``, shapes ``(2N + 2, 2N + 2)`` and ``(2N + 2, N)``."""
        n = self.n_active
        xa = np.ascontiguousarray(np.ravel(x), dtype=np.float64)
        ua = np.zeros(n) if u is None else np.ascontiguousarray(np.ravel(u), dtype=np.float64)
        out: Dict[str, Any] = {}
        for name, flat, shape in self._s._linearize(xa, ua):
            out[name] = float(flat[0]) if not shape else np.array(flat).reshape(shape)
        m = 2 * n + 2
        # Rows: q1dot, q2dot, then q1dd, q2dd.
        a = np.zeros((m, m))
        a[: n + 1, n + 1 :] = np.eye(n + 1)
        a[n + 1 : 2 * n + 1, :n] = out["dq1dd_dq1"]
        a[n + 1 : 2 * n + 1, n] = out["dq1dd_dq2"]
        a[n + 1 : 2 * n + 1, n + 1 : 2 * n + 1] = out["dq1dd_dq1dot"]
        a[n + 1 : 2 * n + 1, 2 * n + 1] = out["dq1dd_dq2dot"]
        a[2 * n + 1, :n] = out["dq2dd_dq1"]
        a[2 * n + 1, n] = out["dq2dd_dq2"]
        a[2 * n + 1, n + 1 : 2 * n + 1] = out["dq2dd_dq1dot"]
        a[2 * n + 1, 2 * n + 1] = out["dq2dd_dq2dot"]
        b = np.zeros((m, n))
        b[n + 1 : 2 * n + 1, :] = out["dq1dd_du"]
        b[2 * n + 1, :] = out["dq2dd_du"]
        out["A"], out["B"] = a, b
        return out

    def __repr__(self) -> str:
        return f"System({self.name!r})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, System) and self._s is other._s

    def __hash__(self) -> int:
        return id(self._s)


def _system(system: Union[str, "os.PathLike[str]", System]) -> System:
    return system if isinstance(system, System) else System(system)


class Run:
    """A simulation's results: numpy arrays of the samples and events, the summary.

    ``t`` (n,), ``x`` (n, 2N + 2), ``u`` and ``brake`` (n, N), ``energy`` and ``v`` (n,),
    ``mode`` (n,) uint8 codes into :data:`MODES`; ``events`` a structured array with fields
    ``t``, ``kind``, ``before``, ``after``; ``summary`` the dict ``simulate --json`` prints;
    ``caught``, ``t_switch``.
    """

    def __init__(self, native: Any, system: System) -> None:
        self._r = native
        self.system = system
        n = native.n_active
        s = native.samples()
        w = 2 * n + 2
        self.t: np.ndarray = s["t"]
        self.x: np.ndarray = s["x"].reshape(-1, w)
        self.u: np.ndarray = s["u"].reshape(-1, n)
        self.brake: np.ndarray = s["brake"].reshape(-1, n)
        self.energy: np.ndarray = s["energy"]
        self.v: np.ndarray = s["v"]
        self.mode: np.ndarray = s["mode"]
        e = native.events()
        kinds = e["kind"]
        width = max([len(k) for k in kinds] + [1])
        ev = np.zeros(
            len(kinds),
            dtype=[("t", "f8"), ("kind", f"U{width}"), ("before", "f8", (w,)), ("after", "f8", (w,))],
        )
        ev["t"] = e["t"]
        ev["kind"] = kinds
        ev["before"] = e["before"].reshape(-1, w)
        ev["after"] = e["after"].reshape(-1, w)
        self.events: np.ndarray = ev
        self.summary_json: str = native.summary_json()
        self.summary: Dict[str, Any] = json.loads(self.summary_json)

    @property
    def caught(self) -> bool:
        """Caught and held by the linear law."""
        return bool(self._r.caught)

    @property
    def t_switch(self) -> Optional[float]:
        """When the linear law took over (s)."""
        return self._r.t_switch

    def to_html(self, path: Union[str, "os.PathLike[str]"]) -> int:
        """Writes the report ``simulate --html`` writes; returns its size in bytes."""
        return self._r.write_html(os.fspath(path))

    def to_gif(self, path: Union[str, "os.PathLike[str]"]) -> int:
        """Writes the GIF ``simulate --gif`` writes; returns its frame count."""
        return self._r.write_gif(os.fspath(path))

    def to_dir(self, path: Union[str, "os.PathLike[str]"]) -> None:
        """Writes what ``simulate --out DIR`` writes (CSV files, summary, figures)."""
        self._r.write_out(os.fspath(path))

    def plot(self, ax: Any = None) -> Any:
        """The passive angle, the energy and the torques over time (matplotlib, an optional
        extra: ``pip install underactuated[plot]``). Returns the figure."""
        try:
            import matplotlib.pyplot as plt
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("Run.plot needs matplotlib: pip install matplotlib") from e
        n = self.system.n_active
        fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7, 6)) if ax is None else (ax[0].figure, ax)
        names = self.system.coordinates
        axes[0].plot(self.t, self.x[:, n], label=names[n])
        for j in range(n):
            axes[0].plot(self.t, self.x[:, j], label=names[j], lw=0.8)
        axes[0].set_ylabel("angle (rad)")
        axes[0].legend(loc="upper right", fontsize="small")
        axes[1].plot(self.t, self.energy)
        axes[1].set_ylabel("energy (J)")
        for j in range(n):
            axes[2].plot(self.t, self.u[:, j], lw=0.8, label=f"u[{j}]")
        axes[2].set_ylabel("torque")
        axes[2].set_xlabel("t (s)")
        if self.t_switch is not None:
            for a in axes:
                a.axvline(self.t_switch, color="k", ls=":", lw=0.8)
        axes[0].set_title(f"{self.system.name}: {'caught' if self.caught else 'not caught'}")
        fig.tight_layout()
        return fig

    def __repr__(self) -> str:
        return (
            f"Run({self.system.name!r}, samples={len(self.t)}, caught={self.caught}, "
            f"t_switch={self.t_switch})"
        )


def simulate(system: Union[str, "os.PathLike[str]", System], **options: Any) -> Run:
    """Simulates ``system`` under the level-set controller, with every option of the
    command line's ``simulate`` as a keyword; see below. Returns a :class:`Run`, whose
    ``summary`` is what ``underactuated simulate SYSTEM ... --json`` prints.

    ``json`` is always on; ``out``, ``html`` and ``gif`` are written as the command writes
    them.
    """
    s = _system(system)
    options.pop("json", None)
    return Run(_native._simulate(s._s, words(**options)), s)


class SweepResult:
    """A sweep's results: ``runs`` (a numpy structured array of ``runs.csv``, one row per
    run, or a pandas DataFrame with ``as_frame=True``), ``summary`` (``summary.json``:
    success rates with Wilson 95% intervals, medians), ``dir`` (the sweep's files)."""

    def __init__(self, summary: Dict[str, Any], runs: np.ndarray, directory: str) -> None:
        self.summary = summary
        self.runs = runs
        self.dir = directory

    def frame(self) -> Any:
        """The runs as a pandas DataFrame (pandas must be installed)."""
        import pandas as pd

        return pd.DataFrame(self.runs)

    def __repr__(self) -> str:
        return f"SweepResult(runs={len(self.runs)}, dir={self.dir!r})"


def _runs_array(text: str) -> np.ndarray:
    rows = list(csv.reader(io.StringIO(text)))
    if not rows:
        return np.zeros(0)
    header, body = rows[0], rows[1:]
    cols = list(zip(*body)) if body else [() for _ in header]
    dtype = []
    data = []
    for name, col in zip(header, cols):
        try:
            vals = [float(v) if v != "" else math.nan for v in col]
            whole = all(math.isfinite(v) and v == int(v) for v in vals)
            kind: Any = "i8" if name in ("index", "brakings") and whole else "f8"
            data.append(np.array(vals, dtype=kind))
        except ValueError:
            width = max([len(v) for v in col] + [1])
            kind = f"U{width}"
            data.append(np.array(col, dtype=kind))
        dtype.append((name, kind))
    out = np.zeros(len(body), dtype=dtype)
    for (name, _), d in zip(dtype, data):
        out[name] = d
    return out


def _progress_bar(progress: Union[bool, Callable[[int, int], Any]]) -> Tuple[Any, Callable[[], None]]:
    """A callback for the sweep's progress: the given one, or tqdm's notebook-aware bar when
    tqdm is installed (else a line on stderr), or none."""
    if callable(progress):
        return progress, lambda: None
    if not progress:
        return None, lambda: None
    try:
        from tqdm.auto import tqdm  # type: ignore

        bar: Dict[str, Any] = {}

        def cb(done: int, total: int) -> None:
            if "b" not in bar:
                bar["b"] = tqdm(total=total, unit="run")
            bar["b"].n = done
            bar["b"].refresh()

        return cb, lambda: bar["b"].close() if "b" in bar else None
    except ImportError:
        import sys

        def line(done: int, total: int) -> None:
            sys.stderr.write(f"\rsweep: {done}/{total} runs")
            sys.stderr.flush()

        return line, lambda: sys.stderr.write("\n")


def sweep(
    system: Union[str, "os.PathLike[str]", System],
    over: str,
    samples: Optional[int] = None,
    *,
    progress: Union[bool, Callable[[int, int], Any]] = True,
    as_frame: bool = False,
    **options: Any,
) -> SweepResult:
    """Many runs over initial states, plant parameters and imperfections, in parallel: the
    command line's ``sweep`` with every option as a keyword (``over="theta=-3:0:61"``,
    ``samples=``, ``mismatch=``, ``noise=``, ``compare=True``, ``threads=``, ...).

    Without ``out=`` the files go to a new temporary directory (``SweepResult.dir``).
    ``progress``: a bar (tqdm's, in notebooks too, when installed), ``False`` for none, or a
    callable ``(done, total)``. Ctrl-C stops the sweep after the chunk under way and raises
    ``KeyboardInterrupt``; the directory then continues with ``resume=True``.
    """
    s = _system(system)
    out = options.pop("out", None)
    directory = os.fspath(out) if out is not None else tempfile.mkdtemp(prefix="underactuated-sweep-")
    w = words(over=over, samples=samples, out=directory, **options)
    cb, close = _progress_bar(progress)
    try:
        summary, runs = _native._sweep(s._s, w, cb)
    finally:
        close()
    result = SweepResult(json.loads(summary), _runs_array(runs), directory)
    if as_frame:
        result.runs = result.frame()
    return result


class TuneResult:
    """What ``tune --json`` prints, as attributes: ``gains`` (dict ``kp kd kc ke``),
    ``weights`` (the LQR's ``q``, ``r``), ``runs`` (per start), ``snippet`` (the
    ``[control]`` table to paste), ``gains_arg`` (for ``simulate(gains=...)``), ``feasible``,
    ``verdict`` (None, or why the command line would exit non-zero), ``json`` (all of it)."""

    def __init__(self, js: Dict[str, Any], verdict: Optional[str]) -> None:
        self.json = js
        self.gains = js.get("gains")
        self.weights = js.get("lqr_weights")
        self.runs = js.get("runs")
        self.snippet = js.get("control_snippet")
        self.gains_arg = js.get("gains_arg", js.get("spong_gains_arg"))
        self.feasible = js.get("feasible")
        self.verdict = verdict

    def __repr__(self) -> str:
        return f"TuneResult(gains={self.gains_arg!r}, feasible={self.feasible}, verdict={self.verdict!r})"


def tune(system: Union[str, "os.PathLike[str]", System], *, strict: bool = False, **options: Any) -> TuneResult:
    """Searches for gains certified by Theorem 2 that catch fastest: the command line's
    ``tune`` with every option as a keyword. With ``strict=True`` a verdict the command line
    exits non-zero on (no certified gains, a start not caught) raises
    :class:`UnderactuatedError`; otherwise it is in ``TuneResult.verdict``."""
    s = _system(system)
    options.pop("json", None)
    js, verdict = _native._tune(s._s, words(**options))
    r = TuneResult(json.loads(js), verdict)
    if strict and verdict is not None:
        raise UnderactuatedError(verdict)
    return r


def check_gains(system: Union[str, "os.PathLike[str]", System], **options: Any) -> Dict[str, Any]:
    """The conditions of Theorem 2 for a system's gains and initial state, and the linear
    law's poles: the dict ``check-gains --json`` prints, with every option as a keyword."""
    s = _system(system)
    options.pop("json", None)
    return json.loads(_native._check_gains(s._s, words(**options)))


class Controller:
    """The real-time controller object, for a loop written in Python against a rig's SDK:
    the configuration ``simulate`` with the same keywords would run (``rig="rate=1000
    encoder=2048"`` for encoder angles, whose velocities it estimates; without a rig it
    reads exact velocities, which :meth:`update` then needs).

    ``reset(t0, q)`` once with the first reading (``q1.., q2``), then ``update(t, q)`` at
    every sample, which returns ``(u, mode)``: the torques and the mode (``swing``,
    ``excite``, ``braking``, ``caught``, ``fault``). ``last`` holds the rest of the last
    update (``brake``, ``impulse``, ``v``, ``energy``, ``cost_ratio``, ``estimate``);
    ``fault`` says why the controller went to its safe state.
    """

    def __init__(self, system: Union[str, "os.PathLike[str]", System], **options: Any) -> None:
        self.system = _system(system)
        self._c = _native._Controller(self.system._s, words(**options))
        self.last: Dict[str, Any] = {}

    @property
    def n_active(self) -> int:
        """Active joints (the length of ``u``)."""
        return self._c.n_active

    @property
    def estimates_velocities(self) -> bool:
        """True when the controller estimates the velocities from the angles."""
        return self._c.estimates_velocities

    @property
    def period(self) -> Optional[float]:
        """The rig's sample period (s), with a rig."""
        return self._c.period

    def reset(self, t0: float, q: Any, qdot: Any = None) -> None:
        """Starts over at ``t0`` from the reading ``q`` (at rest unless ``qdot`` is given)."""
        qd = None if qdot is None else np.ascontiguousarray(qdot, dtype=np.float64)
        self._c.reset(float(t0), np.ascontiguousarray(q, dtype=np.float64), qd)

    def update(self, t: float, q: Any, qdot: Any = None) -> Tuple[np.ndarray, str]:
        """One sample: the reading ``q`` (``q1.., q2``) at ``t`` (and ``qdot`` when measured)
        in; ``(u, mode)`` out."""
        qd = None if qdot is None else np.ascontiguousarray(qdot, dtype=np.float64)
        u, mode, brake, impulse, v, energy, cost, est = self._c.update(
            float(t), np.ascontiguousarray(q, dtype=np.float64), qd
        )
        self.last = {
            "brake": brake,
            "impulse": impulse,
            "v": v,
            "energy": energy,
            "cost_ratio": cost,
            "estimate": est,
        }
        return u, mode

    @property
    def fault(self) -> Optional[str]:
        """The latched fault, as the command line prints it, or None."""
        return self._c.fault

    @property
    def fault_kind(self) -> Optional[str]:
        """The latched fault's kind (``late-sample``, ``non-finite``, ...), or None."""
        return self._c.fault_kind

    @property
    def t_switch(self) -> Optional[float]:
        """When the controller switched to the linear law."""
        return self._c.t_switch


class Plant:
    """The simulator's plant alone, stepped by the caller (a rig without a rig): the
    system's dynamics at the run's initial state (``simulate``'s keywords: ``x0=``,
    ``from_rest=True``, ``brake=``, ``no_dissipation=True``, ...), integrated by the
    simulator's integrator under the torque held over each step."""

    def __init__(self, system: Union[str, "os.PathLike[str]", System], **options: Any) -> None:
        self.system = _system(system)
        self._p = _native._Plant(self.system._s, words(**options))

    @property
    def t(self) -> float:
        """The plant's time (s)."""
        return self._p.t

    @property
    def state(self) -> np.ndarray:
        """The state ``q1.., q2, q1dot.., q2dot``."""
        return self._p.state

    def set_state(self, x: Any, t: float = 0.0) -> None:
        """Sets the state (and the time)."""
        self._p.set_state(float(t), np.ascontiguousarray(np.ravel(x), dtype=np.float64))

    def step(self, dt: float, u: Any) -> Tuple[np.ndarray, np.ndarray]:
        """``dt`` seconds under the torques ``u``: the angles ``q`` and velocities ``qdot``."""
        return self._p.step(float(dt), np.ascontiguousarray(np.ravel(u), dtype=np.float64))

    def set_brake(self, on: bool) -> None:
        """Engages or releases a non-ideal brake; with the ideal brake, ``True`` applies its
        jump (17) at once."""
        self._p.set_brake(bool(on))

    @property
    def energy(self) -> float:
        """The plant's mechanical energy (J)."""
        return self._p.energy


def _options_doc(command: str) -> str:
    """The keywords of a command, from the command line's own definitions."""
    lines = []
    for long, help_text, default, choices, flag in _native._options(command):
        key = long.replace("-", "_")
        kind = "bool" if flag else ("one of " + ", ".join(choices) if choices else "value")
        d = f" (default {default})" if default is not None else ""
        text = " ".join(help_text.split())
        lines.append(f"    {key} ({kind}){d}: {text}")
    return "\n".join(lines)


def _add_options_doc() -> None:
    for fn, cmd in (
        (simulate, "simulate"),
        (sweep, "sweep"),
        (tune, "tune"),
        (check_gains, "check-gains"),
    ):
        fn.__doc__ = (fn.__doc__ or "") + f"\n\n    Keywords (the options of ``{cmd}``):\n\n" + _options_doc(cmd) + "\n"
    for cls in (Controller, Plant):
        cls.__doc__ = (cls.__doc__ or "") + "\n\n    Keywords (the options of ``simulate``):\n\n" + _options_doc("simulate") + "\n"


_add_options_doc()
