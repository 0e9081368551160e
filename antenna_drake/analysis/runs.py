"""Several closed-loop runs at once, reduced to their pointing-error signals (for budgets and envelopes).

A :class:`RunSpec` is one ``simulate_closed_loop`` call; :func:`run_all`
runs a list of them, on up to ``workers`` forked local processes where that
is possible (Linux, this process running one thread; otherwise one after the
other here), and returns :class:`RunSignals`: the time, the pointing error on
the true pose (as ``simulate`` defines it) and the summary of each run.
Results do not depend on where a run ran.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import numpy as np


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
    """

    name: str
    time_s: np.ndarray
    rpy_error_rad: np.ndarray
    summary: dict
    setup: dict
    wind_wrench: np.ndarray | None
    wall_time_s: float

    @property
    def rpy_error_deg(self) -> np.ndarray:
        return np.degrees(self.rpy_error_rad)


def run_one(spec: RunSpec) -> RunSignals:
    """Simulate ``spec`` (health failures propagate as :class:`SimulationHealthError`)."""
    from antenna_drake.control.simulate import simulate_closed_loop

    t0 = time.perf_counter()
    r = simulate_closed_loop(spec.scenario, spec.maneuver, spec.config, controller_scenario=spec.controller_scenario)
    logs = r.logs
    return RunSignals(spec.name, np.asarray(logs["time_s"]), np.asarray(logs["rpy_error_rad"]), dict(r.summary),
                      dict(r.setup), None if "wind_wrench" not in logs else np.asarray(logs["wind_wrench"]),
                      time.perf_counter() - t0)


_FORKED_SPECS: list[RunSpec] = []


def _run_index(i: int) -> RunSignals:
    spec = _FORKED_SPECS[i]
    try:
        return run_one(spec)
    except Exception as e:  # the exception's payload (logs, configs) may not pickle: pass its text
        raise RuntimeError(f"run {spec.name}: {type(e).__name__}: {e}") from None


class RunBatch:
    """Runs started now and collected later (:meth:`results`), so that other work can overlap them.

    With ``workers > 1`` the runs go to a pool of forked processes created here, before this process
    starts any thread (the specs are inherited, not pickled: Drake's SimulatorConfig does not pickle).
    Where forking is not safe (not Linux, or this process already runs other threads) or with one
    worker they run in this process when :meth:`results` is called.
    """

    def __init__(self, specs, workers: int = 1):
        global _FORKED_SPECS
        self.specs = list(specs)
        names = [s.name for s in self.specs]
        if len(set(names)) != len(names):
            raise ValueError(f"run names must be unique: {names}")
        self.workers = max(1, min(int(workers), len(self.specs)))
        if self.workers > 1:
            from antenna_drake.sweep.executors import start_method

            if start_method() != "fork" or _FORKED_SPECS:
                self.workers = 1
        self._pool: Any = None
        self._async: Any = None
        if self.workers > 1:
            import multiprocessing

            _FORKED_SPECS = self.specs
            self._pool = multiprocessing.get_context("fork").Pool(self.workers)
            self._async = self._pool.map_async(_run_index, range(len(self.specs)), chunksize=1)

    def results(self) -> dict[str, RunSignals]:
        """``{name: RunSignals}`` in the order given (waits for the runs; a run's exception propagates)."""
        global _FORKED_SPECS
        if self._pool is None:
            return {s.name: run_one(s) for s in self.specs}
        try:
            out = self._async.get()
        finally:
            self._pool.terminate()
            self._pool.join()
            self._pool = None
            _FORKED_SPECS = []
        return {s.name: r for s, r in zip(self.specs, out)}


def run_all(specs, workers: int = 1) -> dict[str, RunSignals]:
    """Run every spec (see :class:`RunBatch`); ``{name: RunSignals}`` in the order given."""
    return RunBatch(specs, workers).results()


def signal_stats(signal_deg: np.ndarray) -> tuple[float, float]:
    """(maximum, RMS) of a pointing-error signal (N, 3) deg over the run.

    The maximum is over samples and the three rotations (``max_tracking_error_deg``'s definition);
    the RMS is that of the worst rotation, ``max_i sqrt(mean_t e_i^2)``.
    """
    e = np.asarray(signal_deg, float)
    return float(np.max(np.abs(e))), float(np.max(np.sqrt(np.mean(e**2, axis=0))))
