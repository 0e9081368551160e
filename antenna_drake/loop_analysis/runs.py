"""Several closed-loop runs at once, reduced to their pointing-error signals (for budgets and envelopes).

A :class:`RunSpec` is one ``simulate_closed_loop`` call; :func:`run_all`
runs a list of them, on up to ``workers`` forked local processes where that
is possible (Linux, this process running one thread; otherwise one after the
other here), and returns :class:`RunSignals`: the time, the pointing error on
the true pose (as ``simulate`` defines it) and the summary of each run.
:class:`TaskBatch` does the same for any callables (linear analyses beside
the runs). Results do not depend on where a task ran.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import numpy as np

from antenna_drake.control.simulate import simulate_closed_loop
from antenna_drake.pointing import boresight_error_vectors


@dataclasses.dataclass
class RunSpec:
    """One closed-loop run: the plant, the maneuver, the SimulationConfig and the controller's model."""

    name: str
    scenario: Any
    config: Any  # antenna_drake.config.run.SimulationConfig
    controller_scenario: Any = None
    maneuver: Any = "paper"
    description: str = ""


@dataclasses.dataclass
class RunSignals:
    """What a budget needs of one run.

    Attributes
    ----------
    time_s : (N,) s.
    rpy_error_rad : (N, 3) desired minus true roll, pitch, yaw (``E(rpy_d)^-1 log(R_d R^T)``), rad.
    summary : the run's summary (``simulate --json`` keys).
    setup : leg model, controller, derived gains, bushing stiffness.
    wind_wrench : (N, 6) logged wind wrench (N, N m) or None.
    wall_time_s : wall-clock time of the run, s.
    desired_pose : (N, 6) commanded pose (m, rad) or None.
    boresight_axis : (3,) the dish axis in the platform frame.
    """

    name: str
    time_s: np.ndarray
    rpy_error_rad: np.ndarray
    summary: dict
    setup: dict
    wind_wrench: np.ndarray | None
    wall_time_s: float
    desired_pose: np.ndarray | None = None
    boresight_axis: tuple = (0.0, 0.0, 1.0)

    @property
    def rpy_error_deg(self) -> np.ndarray:
        return np.degrees(self.rpy_error_rad)

    def boresight_vectors_deg(self, rpy_error_deg: np.ndarray | None = None) -> np.ndarray:
        """Small-angle boresight error vectors (N, 3) deg of this run's (or the given) roll/pitch/yaw errors
        along its commanded poses (:func:`antenna_drake.pointing.boresight_error_vectors`: linear in the
        errors, so differences of runs on the same commanded path add up)."""
        if self.desired_pose is None:
            raise ValueError(f"run {self.name}: no commanded poses recorded (boresight errors need them)")
        e = self.rpy_error_deg if rpy_error_deg is None else np.asarray(rpy_error_deg, float)
        return boresight_error_vectors(self.desired_pose, e, self.boresight_axis)

    @classmethod
    def from_result(cls, name: str, result, wall_time_s: float = float("nan")) -> RunSignals:
        """The signals of a :class:`~antenna_drake.control.simulate.ClosedLoopResult`."""
        logs = result.logs
        axis = tuple(float(x) for x in result.summary.get("boresight_axis", (0.0, 0.0, 1.0)))
        return cls(name, np.asarray(logs["time_s"]), np.asarray(logs["rpy_error_rad"]), dict(result.summary),
                   dict(result.setup), None if "wind_wrench" not in logs else np.asarray(logs["wind_wrench"]),
                   wall_time_s, np.asarray(logs["desired_pose"]) if "desired_pose" in logs else None, axis)


def run_one(spec: RunSpec) -> RunSignals:
    """Simulate ``spec`` (health failures propagate as :class:`SimulationHealthError`)."""
    t0 = time.perf_counter()
    r = simulate_closed_loop(spec.scenario, spec.maneuver, spec.config, controller_scenario=spec.controller_scenario)
    return RunSignals.from_result(spec.name, r, time.perf_counter() - t0)


_FORKED_TASKS: list = []


def _worker_signals() -> None:
    """A pool worker leaves SIGINT to the command (which stops the batch) and ends quietly on SIGTERM (the
    pool's terminate): it must not inherit the command's handler, which raises KeyboardInterrupt."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _run_task(i: int):
    name, task = _FORKED_TASKS[i]
    try:
        return task()
    except Exception as e:  # the exception's payload (logs, configs) may not pickle: pass its text
        raise RuntimeError(f"task {name}: {type(e).__name__}: {e}") from None


class TaskBatch:
    """Tasks (``name -> callable()``) started now and collected later (:meth:`results`).

    With ``workers > 1`` the tasks go, in the order given, to a pool of forked processes created here
    (the callables are inherited, not pickled: Drake's SimulatorConfig does not pickle; their results
    must pickle). Where forking is not safe (not Linux, or this process already runs other threads or
    another batch) or with one worker they run in this process when :meth:`results` is called.
    Results do not depend on where a task ran.
    """

    def __init__(self, tasks: dict, workers: int = 1):
        global _FORKED_TASKS
        self.tasks = list(tasks.items())
        self.workers = max(1, min(int(workers), len(self.tasks)))
        if self.workers > 1:
            from antenna_drake.sweep.executors import start_method

            if start_method() != "fork" or _FORKED_TASKS:
                self.workers = 1
        self._pool: Any = None
        self._async: Any = None
        if self.workers > 1:
            import multiprocessing

            _FORKED_TASKS = self.tasks
            self._pool = multiprocessing.get_context("fork").Pool(self.workers, initializer=_worker_signals)
            self._async = self._pool.map_async(_run_task, range(len(self.tasks)), chunksize=1)

    def results(self) -> dict:
        """``{name: result}`` in the order given (waits for the tasks; a task's exception propagates)."""
        global _FORKED_TASKS
        if self._pool is None:
            return {name: task() for name, task in self.tasks}
        done = False
        try:
            out = self._async.get()
            done = True
        finally:
            if done:  # every task returned: the workers exit on their own
                self._pool.close()
            else:
                self._pool.terminate()
            self._pool.join()
            self._pool = None
            _FORKED_TASKS = []
        return {name: r for (name, _), r in zip(self.tasks, out)}


def run_batch(specs, workers: int = 1, extra_tasks: dict | None = None) -> TaskBatch:
    """A :class:`TaskBatch` of the runs ``specs`` (named by their names) followed by ``extra_tasks``."""
    import functools

    tasks = {s.name: functools.partial(run_one, s) for s in specs}
    if len(tasks) != len(list(specs)):
        raise ValueError(f"run names must be unique: {[s.name for s in specs]}")
    clash = set(tasks) & set(extra_tasks or {})
    if clash:
        raise ValueError(f"task names used twice: {sorted(clash)}")
    return TaskBatch({**tasks, **(extra_tasks or {})}, workers)


def run_all(specs, workers: int = 1) -> dict[str, RunSignals]:
    """Run every spec; ``{name: RunSignals}`` in the order given."""
    specs = list(specs)
    return run_batch(specs, workers).results()


def signal_stats(signal_deg: np.ndarray) -> tuple[float, float]:
    """(maximum, RMS) of a pointing-error signal (N, 3) deg over the run.

    The maximum is over samples and the three rotations (``max_tracking_error_deg``'s definition);
    the RMS is that of the worst rotation, ``max_i sqrt(mean_t e_i^2)``.
    """
    e = np.asarray(signal_deg, float)
    return float(np.max(np.abs(e))), float(np.max(np.sqrt(np.mean(e**2, axis=0))))


def vector_stats(vectors_deg: np.ndarray) -> tuple[float, float]:
    """(maximum, RMS) over the run of the length of a vector signal (N, 3) deg (a boresight error)."""
    n = np.linalg.norm(np.asarray(vectors_deg, float), axis=-1)
    return float(np.max(n)), float(np.sqrt(np.mean(n**2)))
