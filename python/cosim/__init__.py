"""cosim from Python: your own controller as a cosim node, and runs as NumPy arrays.

Build and install from the repository root (docs/guide/controller.md)::

    pip install ./python

``ControllerNode`` is a controller process started by ``cosim run`` for a
scenario with ``[controller] kind = "external"``: it yields each step's
inputs as NumPy float64 arrays and sends back the torque. ``ObserverNode``
is the same for ``[observer] kind = "external"``: it yields each
measurement and sends back the estimate q̂, q̂̇. The node protocol
(iceoryx2, the futex wake-up, the lockstep checks) runs in the Rust
extension ``cosim._cosim``, which waits without holding the GIL.

``run`` runs a scenario with either engine and returns the summary (a dict)
and the trace (a NumPy structured array; ``Run.frame()`` gives a pandas
DataFrame when pandas is installed).
"""

from __future__ import annotations

import json
import os
import pathlib
import sys
import tomllib
import traceback
import weakref
from collections import namedtuple
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from . import _cosim
from ._cosim import PROTOCOL_VERSION, NodeError

__all__ = ["ControllerNode", "Step", "ObserverNode", "ObserverStep", "Model", "NodeError", "PROTOCOL_VERSION", "Run", "run", "read_trace"]

Step = _cosim.Step
ObserverStep = _cosim.ObserverStep

Model = namedtuple("Model", "M cqd g")
Model.__doc__ = """The scenario's nominal model at one state: the inertia matrix M(q)
(dof × dof), the Coriolis and centripetal torque C(q, q̇) q̇ and the gravity G(q)."""

# Nodes that have not finished: an uncaught exception is reported through them.
_live: "weakref.WeakSet[_Joined]" = weakref.WeakSet()
_previous_hook = sys.excepthook


def _describe(exc: BaseException) -> str:
    """'Python exception ZeroDivisionError: division by zero (at law.py:12 in law)'."""
    where = ""
    tb = traceback.extract_tb(exc.__traceback__)
    if tb:
        f = tb[-1]
        where = f" (at {os.path.basename(f.filename)}:{f.lineno} in {f.name})"
    text = str(exc)
    return f"Python exception {type(exc).__name__}" + (f": {text}" if text else "") + where


def _excepthook(kind, exc, tb):
    if not isinstance(exc, NodeError):
        for node in list(_live):
            node.fail(_describe(exc))
    _previous_hook(kind, exc, tb)


sys.excepthook = _excepthook


class _Joined:
    """What ControllerNode and ObserverNode share: the parsed scenario, and
    an escaping exception sent to the supervisor (``with`` and the hook)."""

    def __init__(self, run: str | None = None):
        """Joins run ``run`` (default: the ``COSIM_RUN`` environment variable)."""
        self._config: dict | None = None
        _live.add(self)

    @property
    def scenario(self) -> dict:
        """The run's resolved scenario (the parsed ``config.toml``)."""
        if self._config is None:
            self._config = tomllib.loads(self.scenario_toml)
        return self._config

    def __enter__(self):
        return self

    def __exit__(self, kind, exc, tb) -> bool:
        if exc is not None and not isinstance(exc, NodeError):
            self.fail(_describe(exc))
        return False


class ControllerNode(_Joined, _cosim.Controller):
    """The controller node of a run, joined from the environment ``cosim run`` sets.

    Use it as an iterator, replying once per step::

        node = cosim.ControllerNode()
        for step in node:
            e, ed = step.q - step.q_ref, step.qd - step.qd_ref
            node.reply(-200.0 * e - 30.0 * ed, s=ed + e)

    or hand it a law with ``node.run(law)``, where ``law(step)`` returns the
    torque, ``(tau, s)`` or ``(tau, s, aux)``. A law with diagnostics names
    them when it joins, ``cosim.ControllerNode(aux_names=["w_norm"])``, and
    sends one value per name, ``node.reply(tau, s, aux=[w])``: the trace
    records them as columns of those names. Each ``step`` (a ``cosim.Step``) has ``k``,
    ``t`` and the float64 arrays ``q``, ``qd`` (the observer's estimate),
    ``q_ref``, ``qd_ref``, ``qdd_ref``. An exception that escapes the loop
    (or the law) is sent to the supervisor, which ends the run naming this
    node, the step and the exception; the trace up to that step is kept.

    The iteration and ``reply`` are the Rust extension's own methods (no
    Python layer per step); waiting for a step releases the GIL.
    """

    def __init__(self, run: str | None = None, aux_names: Sequence[str] = ()):
        """Joins run ``run`` (default: ``COSIM_RUN``); ``aux_names`` names the
        diagnostics each reply's ``aux`` carries (at most 26)."""
        super().__init__(run)

    def model(self, q: Sequence[float], qd: Sequence[float]) -> Model:
        """The scenario's nominal model at (q, qd): ``Model(M, cqd, g)``."""
        return Model._make(self.terms(q, qd))

    def run(self, law: Callable[[Step], Any]) -> None:
        """Answers every step with ``law(step)``: the torque, ``(tau, s)`` or ``(tau, s, aux)``."""
        try:
            for step in self:
                out = law(step)
                if isinstance(out, tuple):
                    self.reply(*out)
                else:
                    self.reply(out)
        except NodeError:
            raise
        except BaseException as e:
            self.fail(_describe(e))
            raise


class ObserverNode(_Joined, _cosim.Observer):
    """The observer node of a run, joined from the environment ``cosim run`` sets.

    Use it as an iterator, replying once per step with the estimate::

        node = cosim.ObserverNode()
        for step in node:
            node.reply(step.q, step.qd)   # the measured state, as pass_through

    or hand it a law with ``node.run(law)``, where ``law(step)`` returns
    ``(q_hat, qd_hat)``. Each ``step`` (a ``cosim.ObserverStep``) has ``k``,
    ``t``, the float64 arrays ``q``, ``qd`` (measured), ``tau`` (applied over
    the previous period) and ``held`` (dropout mask). An exception that
    escapes is sent to the supervisor, which ends the run naming this node
    and the step.
    """

    def run(self, law: Callable[[ObserverStep], Any]) -> None:
        """Answers every step with ``law(step)`` = ``(q_hat, qd_hat)``."""
        try:
            for step in self:
                q_hat, qd_hat = law(step)
                self.reply(q_hat, qd_hat)
        except NodeError:
            raise
        except BaseException as e:
            self.fail(_describe(e))
            raise


def _toml(v: Any) -> str:
    """A value as --set takes it (a bare string stays bare, as on the command line)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float, np.floating, np.integer)):
        return repr(float(v)) if isinstance(v, (float, np.floating)) else str(int(v))
    if isinstance(v, str):
        return v
    if isinstance(v, (list, tuple, np.ndarray)):
        return "[" + ", ".join(json.dumps(x) if isinstance(x, str) else _toml(x) for x in v) + "]"
    raise TypeError(f"cannot pass {v!r} as a scenario value")


# The trace's integer columns; every other column is float64.
_INT_COLUMNS = {"fault": np.uint64, "safety": np.uint32, "dropped": np.uint8}


def read_trace(path: str | os.PathLike) -> np.ndarray:
    """A run's ``trace.csv`` as a NumPy structured array, one field per column
    (float64; ``fault``, ``safety`` and ``dropped`` as integers)."""
    path = pathlib.Path(path)
    with open(path) as f:
        names = f.readline().strip().split(",")
    dtype = np.dtype([(n, _INT_COLUMNS.get(n, np.float64)) for n in names])
    return np.atleast_1d(np.loadtxt(path, delimiter=",", skiprows=1, dtype=dtype))


class Run:
    """A finished run: ``summary`` (summary.json as a dict), ``trace`` (a
    structured array) and ``dir`` (the run directory). Unpacks as
    ``summary, trace = cosim.run(...)``."""

    def __init__(self, summary: dict, trace: np.ndarray, dir: pathlib.Path):
        self.summary = summary
        self.trace = trace
        self.dir = dir

    def __iter__(self):
        return iter((self.summary, self.trace))

    def frame(self):
        """The trace as a pandas DataFrame (needs pandas: ``pip install pandas``)."""
        try:
            import pandas
        except ImportError as e:
            raise ImportError("Run.frame() needs pandas: pip install pandas") from e
        return pandas.DataFrame(self.trace)

    def __repr__(self) -> str:
        s = self.summary
        return f"<cosim.Run {s.get('run_id')} {s.get('status')}: {s.get('steps')} steps in {self.dir}>"


def run(
    scenario: str | os.PathLike | None = None,
    set: Mapping[str, Any] | Sequence[str] | None = None,
    engine: str = "distributed",
    out: str | os.PathLike | None = None,
    name: str | None = None,
    step_deadline: float = 5.0,
    force: bool = False,
) -> Run:
    """Runs ``scenario`` (a TOML file; None: the embedded default) like
    ``cosim run``: ``set`` overrides keys ({"controller.kind": "pd"} or
    ["controller.kind=pd"]), ``engine`` is "distributed" (the process graph;
    cosim's own nodes run as ``python -m cosim node``) or "in-process";
    ``out`` is the run directory (default ``runs/<run id>``), which must
    not hold files yet unless ``force`` (then the run's files are replaced,
    as ``cosim run --force``). The scenario is read and checked by the same
    code as ``cosim run`` (``cosim.run("/dev/zero")`` fails at once). Bad
    input raises ValueError naming the field; a run that fails
    after it started returns with ``summary["status"] == "aborted"`` and
    the ``reason``; one that ran to its end but whose command or error blew
    up (past 100 × its scale) with ``"unstable"`` and the ``reason`` naming
    the joint and the instant, as ``cosim run`` (exit code 4)."""
    if set is None:
        sets = []
    elif isinstance(set, Mapping):
        sets = [f"{k}={_toml(v)}" for k, v in set.items()]
    else:
        sets = list(set)
    program = [sys.executable, "-m", "cosim", "node"]
    text, dir = _cosim.run(
        None if scenario is None else os.fspath(scenario),
        sets,
        engine,
        None if out is None else os.fspath(out),
        name,
        program,
        float(step_deadline),
        bool(force),
    )
    dir = pathlib.Path(dir)
    return Run(json.loads(text), read_trace(dir / "trace.csv"), dir)
