"""Per-sample metrics as registered analyses.

A metric is a picklable object with a :attr:`~Metric.name`, its output
:attr:`~Metric.columns` (units in the names) and :meth:`~Metric.evaluate`,
which gets the feasible poses of one scenario group at a time. Adding one is
one class plus one registration::

    class RollTwice(Metric):
        name, columns = "roll_twice", ("roll_twice_rad",)

        def evaluate(self, ctx, X):
            return {"roll_twice_rad": 2 * X[:, 3]}

    register_metric("roll_twice", RollTwice)   # then metrics=["roll_twice"] or --metrics roll_twice

A metric may declare limits a sample must keep, ``limits = (("my_force_n", "<=", "legs.force_limit_n"),)``
(a column, ``<=`` or ``>=``, a numeric scenario field): the sweep's ``within_limits`` column is 0 where an
``ok`` sample is beyond any declared limit (:func:`antenna_drake.sweep.chunks.within_limits`).

Shipped metrics: ``kinematics`` (always), ``static_forces`` and
``dynamic_forces`` (closed-form Newton-Euler model), ``modal`` (first six
frequencies; lowest closure mode with ``method="linearize"``), ``harmonic``
(exact FRF peaks for 500 N at C), ``tracking`` (closed loop, opt-in).
Settings errors name the metric's field (``harmonic.damping_ratio``).
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Callable, Iterable, Sequence

import numpy as np

from antenna_drake import kinematics as kin
from antenna_drake.analysis.defaults import HARMONIC_FORCE_N, MODAL_DAMPING_RATIO
from antenna_drake.config.scenario import Scenario
from antenna_drake.config.validation import ConfigError, choice, in_range
from antenna_drake.sweep.errors import SweepSpecError


def _checked(check: Callable, value, field: str, *args, **kw):
    """Run a :mod:`~antenna_drake.config.validation` check; its error as a SweepSpecError of ``field``."""
    try:
        return check(value, field, *args, **kw)
    except ConfigError as e:
        msg = str(e)
        raise SweepSpecError(field, msg[len(field):] if msg.startswith(field) else f": {msg}") from None


class GroupContext:
    """What a worker knows about one scenario group: the scenario, its geometry and a cache.

    Metrics keep expensive objects (a built plant, an analyser) in
    :attr:`cache` through :meth:`cached`, so a worker builds them once per
    scenario and reuses them for every chunk of that scenario it runs;
    :attr:`build_time_s` sums the time spent building them (s).
    """

    def __init__(self, scenario: Scenario):
        self.scenario = scenario
        self.geometry = scenario.geometry()
        self.cache: dict = {}
        self.build_time_s = 0.0

    def cached(self, key, factory: Callable):
        """``cache[key]``, made by ``factory()`` (timed into :attr:`build_time_s`) the first time."""
        if key not in self.cache:
            t0 = time.perf_counter()
            self.cache[key] = factory()
            self.build_time_s += time.perf_counter() - t0
        return self.cache[key]


class Metric:
    """Base class of a per-sample metric (a picklable plug-in).

    Subclasses set :attr:`name` and :attr:`columns` and implement
    :meth:`evaluate`, which gets the feasible poses X (n, 6) [m, rad] of one
    scenario group at a time and returns one array of shape (n,) per column
    (NaN where a value does not exist) and optionally ``"_errors"``:
    {position in the batch: message} for samples that failed. A metric that
    raises marks all the samples of the batch ``status = error`` with the
    message as ``reason``; the sweep goes on.
    """

    name: str = "metric"
    columns: tuple[str, ...] = ()
    #: Limits a sample must keep: ``(column, "<=" or ">=", scenario field path)``, e.g.
    #: ``("static_force_max_abs_n", "<=", "legs.force_limit_n")``; judged into the sweep's ``within_limits``.
    limits: tuple[tuple[str, str, str], ...] = ()

    def evaluate(self, ctx: GroupContext, X: np.ndarray) -> dict[str, np.ndarray]:  # pragma: no cover
        raise NotImplementedError

    def config(self) -> dict:
        """Settings that change the results (part of the sweep fingerprint)."""
        return {k: v for k, v in vars(self).items() if not k.startswith("_")}

    def preload(self) -> None:
        """Import what :meth:`evaluate` needs (called once before worker processes are forked)."""


class KinematicsMetric(Metric):
    """Leg lengths (m) and the dimensionless Jacobian condition number (always evaluated)."""

    name = "kinematics"
    columns = ("leg_length_min_m", "leg_length_max_m", "jacobian_condition")
    limits = (("leg_length_min_m", ">=", "legs.length_min_m"), ("leg_length_max_m", "<=", "legs.length_max_m"))

    def evaluate(self, ctx, X):
        L = kin.leg_lengths(ctx.geometry, X)
        return {"leg_length_min_m": L.min(axis=1), "leg_length_max_m": L.max(axis=1),
                "jacobian_condition": np.atleast_1d(kin.jacobian_condition(ctx.geometry, X))}


def _closed_form(ctx: GroupContext):
    from antenna_drake.closed_form import ClosedFormModel

    return ctx.cached("closed_form", lambda: ClosedFormModel(ctx.scenario))


def _modal_analyser(ctx: GroupContext):
    from antenna_drake.analysis.modal import ModalAnalyser

    return ctx.cached("modal_analyser", lambda: ModalAnalyser(ctx.scenario))


class StaticForcesMetric(Metric):
    """Actuator forces holding the platform (and payload) still under gravity.

    From the closed-form Newton-Euler model (:class:`~antenna_drake.closed_form.ClosedFormModel`,
    link masses included), V = Vdot = 0. Columns in N, positive extends the leg:
    the largest compression (``static_force_min_n``), the largest tension
    (``static_force_max_n``) and the largest magnitude over the six legs.
    """

    name = "static_forces"
    columns = ("static_force_min_n", "static_force_max_n", "static_force_max_abs_n")
    limits = (("static_force_max_abs_n", "<=", "legs.force_limit_n"),)

    def preload(self):
        import antenna_drake.closed_form  # noqa: F401

    def evaluate(self, ctx, X):
        Z = np.zeros_like(X)
        tau = _closed_form(ctx).actuator_forces(X, Z, Z)
        return {"static_force_min_n": tau.min(axis=1), "static_force_max_n": tau.max(axis=1),
                "static_force_max_abs_n": np.abs(tau).max(axis=1)}


class DynamicForcesMetric(Metric):
    """Largest actuator force while swinging through the sample pose.

    The platform passes the pose rotating about the world x axis (roll) or y
    axis (pitch), in either sense, with angular rate ``swing_rate_deg_s`` and,
    independently signed, angular acceleration ``swing_accel_deg_s2`` (8
    cases per pose, evaluated in one batched closed-form call, gravity
    included). Column ``dynamic_force_max_abs_n`` (N): the largest magnitude
    over legs and cases; ``dynamic_force_increase_n``: its excess over the
    static value (N).
    """

    name = "dynamic_forces"
    columns = ("dynamic_force_max_abs_n", "dynamic_force_increase_n")
    limits = (("dynamic_force_max_abs_n", "<=", "legs.force_limit_n"),)

    def __init__(self, swing_rate_deg_s: float = 20.0, swing_accel_deg_s2: float = 40.0):
        self.swing_rate_deg_s = _checked(in_range, swing_rate_deg_s, "dynamic_forces.swing_rate_deg_s", 0, 3600)
        self.swing_accel_deg_s2 = _checked(in_range, swing_accel_deg_s2, "dynamic_forces.swing_accel_deg_s2",
                                           0, 3600)

    preload = StaticForcesMetric.preload

    def evaluate(self, ctx, X):
        n = X.shape[0]
        w, a = math.radians(self.swing_rate_deg_s), math.radians(self.swing_accel_deg_s2)
        cases_V, cases_A = [], []
        for axis in (3, 4):
            for sw in (1.0, -1.0):
                for sa in (1.0, -1.0):
                    V = np.zeros(6)
                    A = np.zeros(6)
                    V[axis], A[axis] = sw * w, sa * a
                    cases_V.append(V)
                    cases_A.append(A)
        k = len(cases_V)
        Xr = np.repeat(X, k, axis=0)
        Vr = np.tile(np.array(cases_V), (n, 1))
        Ar = np.tile(np.array(cases_A), (n, 1))
        model = _closed_form(ctx)
        dyn = np.abs(model.actuator_forces(Xr, Vr, Ar)).reshape(n, k * 6).max(axis=1)
        Z = np.zeros_like(X)
        stat = np.abs(model.actuator_forces(X, Z, Z)).max(axis=1)
        return {"dynamic_force_max_abs_n": dyn, "dynamic_force_increase_n": dyn - stat}


_MODAL_METHODS = ("rigid_loop", "linearize")


class ModalMetric(Metric):
    """First six natural frequencies and the lowest closure mode (:mod:`antenna_drake.analysis.modal`).

    One :class:`~antenna_drake.analysis.modal.ModalAnalyser` per scenario
    group and worker (the plant and context are built once). ``method``:
    ``"rigid_loop"`` (default; exact rigid-joint loops, the fast path, no
    closure modes so ``lowest_closure_mode_hz`` is NaN) or ``"linearize"``
    (Drake ``Linearize`` of the bushing plant, closure modes included).
    Columns: ``freq_1_hz`` ... ``freq_6_hz`` ascending (Hz),
    ``lowest_closure_mode_hz`` (Hz), ``modal_damping_ratio_1`` (1).
    A pose whose analysis fails is recorded as ``error`` with the message.
    """

    name = "modal"
    columns = tuple(f"freq_{i}_hz" for i in range(1, 7)) + ("lowest_closure_mode_hz", "modal_damping_ratio_1")

    def __init__(self, method: str = "rigid_loop"):
        self.method = _checked(choice, method, "modal.method", _MODAL_METHODS)

    def preload(self):
        import antenna_drake.analysis.modal  # noqa: F401

    def evaluate(self, ctx, X):
        from antenna_drake.analysis.modal import require_statically_stable

        an = _modal_analyser(ctx)
        out = {c: np.full(X.shape[0], np.nan) for c in self.columns}
        errors = {}
        results = ctx.cache["modal_results"] = {"method": self.method}  # reused by the FRF metric
        for i, x in enumerate(X):  # one Drake evaluation per pose
            try:
                r = an.analyse(x, method=self.method, check_workspace=False)  # checked in run_chunk
                require_statically_stable(r, "at this pose")  # its 0 Hz modes are not frequencies
            except Exception as e:
                errors[i] = f"{type(e).__name__}: {e}"
                continue
            results[x.tobytes()] = r
            for j in range(6):
                out[f"freq_{j + 1}_hz"][i] = r.frequencies_hz[j]
            out["lowest_closure_mode_hz"][i] = r.lowest_closure_mode_hz
            out["modal_damping_ratio_1"][i] = r.damping_ratios[0]
        out["_errors"] = errors
        return out


class HarmonicMetric(Metric):
    """Peak harmonic response at the platform centre (:mod:`antenna_drake.analysis.frf`).

    A harmonic force of ``amplitude_n`` along world x, y and z at C, modal
    damping ratio ``damping_ratio`` on every mode, frequencies
    [0, ``f_max_hz``]; each resonance peak is located exactly (not on a grid).
    Columns: ``peak_response_{x,y,z}_mm`` (mm, displacement amplitude along
    the force), ``peak_response_max_mm`` and its ``peak_response_frequency_hz``.
    Uses the modal result of the ``modal`` metric when both run (same method).
    """

    name = "harmonic"
    columns = ("peak_response_x_mm", "peak_response_y_mm", "peak_response_z_mm", "peak_response_max_mm",
               "peak_response_frequency_hz")

    def __init__(self, amplitude_n: float = HARMONIC_FORCE_N, damping_ratio: float = MODAL_DAMPING_RATIO,
                 f_max_hz: float = 100.0,
                 method: str = "rigid_loop"):
        self.amplitude_n = _checked(in_range, amplitude_n, "harmonic.amplitude_n", 0, 1e9, "N",
                                    lo_open=True, hi_open=True)
        self.damping_ratio = _checked(in_range, damping_ratio, "harmonic.damping_ratio", 0, 1, hi_open=True)
        self.f_max_hz = _checked(in_range, f_max_hz, "harmonic.f_max_hz", 0, 1e6, "Hz", lo_open=True, hi_open=True)
        self.method = _checked(choice, method, "harmonic.method", _MODAL_METHODS)

    def preload(self):
        import antenna_drake.analysis.frf  # noqa: F401
        import antenna_drake.analysis.modal  # noqa: F401

    def evaluate(self, ctx, X):
        from antenna_drake.analysis.frf import harmonic_response
        from antenna_drake.analysis.modal import require_statically_stable

        cached = ctx.cache.get("modal_results", {})
        if cached.get("method") != self.method:
            cached = {}
        an = _modal_analyser(ctx)
        out = {c: np.full(X.shape[0], np.nan) for c in self.columns}
        errors = {}
        for i, x in enumerate(X):
            try:
                r = cached.get(x.tobytes()) or an.analyse(x, method=self.method, check_workspace=False)
                require_statically_stable(r, "at this pose")
                h = harmonic_response(r, amplitude_n=self.amplitude_n, damping_ratio=self.damping_ratio,
                                      f_min_hz=0.0, f_max_hz=self.f_max_hz, num_frequencies=2)
            except Exception as e:
                errors[i] = f"{type(e).__name__}: {e}"
                continue
            for j, d in enumerate("xyz"):
                out[f"peak_response_{d}_mm"][i] = h.peak_amplitude_mm[j]
            j = int(np.argmax(h.peak_amplitude_mm))
            out["peak_response_max_mm"][i] = h.peak_amplitude_mm[j]
            out["peak_response_frequency_hz"][i] = h.peak_frequency_hz[j]
        out["_errors"] = errors
        return out


class TrackingMetric(Metric):
    """Closed-loop tracking of a manoeuvre (:func:`antenna_drake.control.simulate.simulate_closed_loop`).

    One headless simulation per scenario group (the manoeuvre starts at the
    home pose, so pose parameters do not enter: every sample of a scenario
    gets the same values). Opt-in (seconds per scenario). Columns:
    ``max_tracking_error_deg`` (largest roll/pitch/yaw component, deg),
    ``max_position_error_m`` (m), ``closed_loop_max_force_n`` (N),
    ``closed_loop_real_time_factor`` (1; a timing, not a result of the model),
    ``max_boresight_error_deg``, ``rms_boresight_error_deg`` and ``final_boresight_error_deg``
    (the angle between the commanded and the actual dish axis, deg; final: the mean over the antenna's
    final window) and ``closed_loop_max_speed_m_s`` (largest nut speed, m/s; NaN for ideal-force legs).
    The manoeuvre name is checked when the metric is made (before any work).
    """

    name = "tracking"
    columns = ("max_tracking_error_deg", "max_position_error_m", "closed_loop_max_force_n",
               "closed_loop_real_time_factor", "max_boresight_error_deg", "rms_boresight_error_deg",
               "final_boresight_error_deg", "closed_loop_max_speed_m_s")
    limits = (("closed_loop_max_force_n", "<=", "legs.force_limit_n"),
              ("closed_loop_max_speed_m_s", "<=", "actuator.speed_limit_m_s"))

    def __init__(self, maneuver: str = "paper", duration_s: float | None = None):
        if duration_s is not None:
            duration_s = _checked(in_range, duration_s, "tracking.duration_s", 0, 3600, "s", lo_open=True)
        _checked(choice, maneuver, "tracking.maneuver", _known_maneuvers())
        self.maneuver, self.duration_s = str(maneuver), duration_s

    def preload(self):
        import antenna_drake.control.simulate  # noqa: F401

    def evaluate(self, ctx, X):
        key = ("tracking", self.maneuver, self.duration_s)
        if key not in ctx.cache:
            from antenna_drake.control.simulate import SimulationConfig, simulate_closed_loop

            t0 = time.perf_counter()
            r = simulate_closed_loop(ctx.scenario, self.maneuver, SimulationConfig(duration_s=self.duration_s))
            ctx.cache[key] = r.summary
            ctx.build_time_s += time.perf_counter() - t0
        sm = ctx.cache[key]
        n = X.shape[0]
        return {"max_tracking_error_deg": np.full(n, sm["max_tracking_error_deg"]),
                "max_position_error_m": np.full(n, sm["max_position_error_m"]),
                "closed_loop_max_force_n": np.full(n, sm["max_actuator_force_n"]),
                "closed_loop_real_time_factor": np.full(n, sm["real_time_factor"]),
                **{c: np.full(n, sm[c]) for c in ("max_boresight_error_deg", "rms_boresight_error_deg",
                                                  "final_boresight_error_deg")},
                "closed_loop_max_speed_m_s": np.full(n, sm.get("max_actuator_speed_m_s", np.nan))}


def _known_maneuvers() -> list[str]:
    """Names of the shipped manoeuvres."""
    from antenna_drake.config.maneuver import MANEUVERS

    return list(MANEUVERS)


#: Metric classes by name; extend with :func:`register_metric`.
METRICS: dict[str, type[Metric]] = {}
#: What ``antenna-drake sweep`` evaluates without ``--metrics`` (tracking is opt-in: seconds per scenario).
CLI_DEFAULT_METRICS: tuple[str, ...] = ("kinematics", "static_forces", "dynamic_forces", "modal", "harmonic")
DEFAULT_METRICS: tuple[str, ...] = ("kinematics",)
_RESERVED_COLUMNS = {"sample_index", "status", "reason", "within_limits"}


def register_metric(name: str, cls: type, *, replace: bool = False) -> type:
    """Make metric class ``cls`` available as ``name`` (``metrics=[name]``, ``--metrics name``).

    ``cls`` must subclass :class:`Metric`, be constructible with keyword
    settings only, and have ``cls.name == name`` and column names (units in
    them) that no other registered metric or parameter uses. Returns ``cls``.
    """
    from antenna_drake.parameters import PARAMETERS

    if not isinstance(name, str) or not re.fullmatch(r"[a-z][a-z0-9_]*", name):
        raise SweepSpecError("metrics", f": metric name {name!r} must be lower-case letters, digits and _")
    if not (isinstance(cls, type) and issubclass(cls, Metric)):
        raise SweepSpecError("metrics", f": {name}: {cls!r} is not a subclass of antenna_drake.sweep.Metric")
    if getattr(cls, "name", None) != name:
        raise SweepSpecError("metrics", f": {name}: the class's name attribute is {cls.name!r}, not {name!r}")
    cols = tuple(cls.columns)
    if not cols or not all(isinstance(c, str) and re.fullmatch(r"[a-z][a-z0-9_]*", c) for c in cols):
        raise SweepSpecError("metrics", f": {name}: columns must be a non-empty tuple of lower-case names")
    if name in METRICS and not replace and METRICS[name] is not cls:
        raise SweepSpecError("metrics", f": metric '{name}' is already registered ({METRICS[name].__qualname__})")
    taken = {c: m for m, k in METRICS.items() if m != name for c in k.columns}
    clash = [c for c in cols if c in taken or c in _RESERVED_COLUMNS or c in PARAMETERS]
    if clash or len(set(cols)) != len(cols):
        owner = taken.get(clash[0], "a parameter or reserved column") if clash else "itself"
        raise SweepSpecError("metrics", f": {name}: column '{clash[0] if clash else cols}' is already used by "
                                        f"{owner}")
    for lim in tuple(getattr(cls, "limits", ())):
        ok = isinstance(lim, tuple) and len(lim) == 3 and lim[0] in cols and lim[1] in ("<=", ">=")
        try:
            obj = Scenario()
            for part in str(lim[2]).split("."):
                obj = getattr(obj, part)
            ok = ok and isinstance(obj, (int, float)) and not isinstance(obj, bool)
        except (AttributeError, IndexError, TypeError):
            ok = False
        if not ok:
            raise SweepSpecError("metrics", f": {name}: limit {lim!r} must be (one of its columns, '<=' or '>=', "
                                            f"a numeric scenario field such as 'legs.force_limit_n')")
    METRICS[name] = cls
    return cls


for _cls in (KinematicsMetric, StaticForcesMetric, DynamicForcesMetric, ModalMetric, HarmonicMetric,
             TrackingMetric):
    register_metric(_cls.name, _cls)


def make_metrics(names: Iterable[str], settings: dict[str, dict] | None = None) -> list[Metric]:
    """Metric objects for ``names`` (``kinematics`` is always first).

    ``settings`` maps a metric name to keyword arguments of its class
    (e.g. ``{"dynamic_forces": {"swing_rate_deg_s": 10.0}}``).
    """
    import difflib

    names = list(dict.fromkeys(["kinematics", *names]))
    settings = settings or {}
    for n in [*names, *settings]:
        if n not in METRICS:
            close = difflib.get_close_matches(str(n), list(METRICS), n=1)
            hint = f"; did you mean '{close[0]}'?" if close else ""
            raise SweepSpecError("metrics", f": unknown metric '{n}'{hint} (known metrics: {', '.join(METRICS)})")
    return [METRICS[n](**settings.get(n, {})) for n in names]


def resolve_metrics(metrics: Sequence[Metric] | Sequence[str]) -> list[Metric]:
    """Metric objects from names or objects, ``kinematics`` first (added when missing)."""
    objs: list[Metric] = (make_metrics([str(m) for m in metrics]) if all(isinstance(m, str) for m in metrics)
                          else [m for m in metrics if isinstance(m, Metric)])
    if not objs or objs[0].name != "kinematics":
        objs = [KinematicsMetric(), *[m for m in objs if m.name != "kinematics"]]
    return objs
