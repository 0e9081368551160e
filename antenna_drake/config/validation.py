"""Field checks shared by every configuration section: one message style, overflow-safe.

Every check names the field (its dotted path in the YAML file) and the allowed
range, and raises :class:`ConfigError` (or the subclass given as ``error``).
Numbers are checked for type (``bool`` is not a number), finiteness and range
before any arithmetic, and the physical checks (inertia tensors, joint
layouts) scale their inputs first so that huge but finite values never
overflow into ``inf``/``nan`` and slip through.

Examples
--------
>>> in_range(2.0, "legs.stiffness_n_per_m", 0.0, 1e14, "N/m", lo_open=True)
2.0
>>> try:
...     in_range(-1.0, "legs.stiffness_n_per_m", 0.0, 1e14, "N/m", lo_open=True)
... except ConfigError as e:
...     print(e)
legs.stiffness_n_per_m = -1 N/m is outside the allowed range (0, 1e+14] N/m
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np


class ConfigError(ValueError):
    """A configuration value outside its allowed range; the message names the field."""


class ScenarioError(ConfigError):
    """A scenario field outside its allowed range; the message names the field."""


def _unit(unit: str) -> str:
    return f" {unit}" if unit else ""


def finite(value, field: str, error: type[ConfigError] = ConfigError) -> float:
    """``value`` as a finite float (not a bool, not a string)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise error(f"{field} = {value!r} is not a number")
    try:
        v = float(value)
    except OverflowError:
        raise error(f"{field} = {value!r} is too large (must be a finite number)") from None
    if not math.isfinite(v):
        raise error(f"{field} = {v} must be a finite number")
    return v


def range_text(lo: float, hi: float, lo_open: bool = False, hi_open: bool = False, unit: str = "") -> str:
    """``[lo, hi]`` with open ends as parentheses, e.g. ``(0, 1e+14] N/m``."""
    lb = "(" if lo_open else "["
    rb = ")" if hi_open else "]"
    return f"{lb}{lo:g}, {hi:g}{rb}{_unit(unit)}"


def _finite_in(value, field: str, allowed: str, error: type[ConfigError]) -> float:
    try:
        return finite(value, field, error)
    except ConfigError as e:
        raise error(f"{e} in the allowed range {allowed}") from None


def _shown(v: float) -> str:
    """``v`` as short as ``:g`` writes it, or in full where that would round it (1.0000001 is not "1")."""
    short = f"{v:g}"
    return short if float(short) == v else repr(float(v))


def in_range(value, field: str, lo: float, hi: float, unit: str = "", *, lo_open: bool = False,
             hi_open: bool = False, error: type[ConfigError] = ConfigError) -> float:
    """``value`` as a float inside [lo, hi] (open ends where asked)."""
    v = _finite_in(value, field, range_text(lo, hi, lo_open, hi_open, unit), error)
    ok = (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)
    if not ok:
        raise error(f"{field} = {_shown(v)}{_unit(unit)} is outside the allowed range "
                    f"{range_text(lo, hi, lo_open, hi_open, unit)}")
    return v


def positive(value, field: str, unit: str = "", hi: float = math.inf,
             error: type[ConfigError] = ConfigError) -> float:
    """A number > 0 (and <= ``hi``)."""
    v = _finite_in(value, field, range_text(0.0, hi, True, math.isinf(hi), unit), error)
    if v <= 0:
        raise error(f"{field} = {_shown(v)}{_unit(unit)} must be > 0 (allowed range "
                    f"{range_text(0.0, hi, True, math.isinf(hi), unit)})")
    if v > hi:
        raise error(f"{field} = {_shown(v)}{_unit(unit)} is outside the allowed range "
                    f"{range_text(0.0, hi, True, False, unit)}")
    return v


def nonnegative(value, field: str, unit: str = "", hi: float = math.inf,
                error: type[ConfigError] = ConfigError) -> float:
    """A number >= 0 (and <= ``hi``)."""
    v = _finite_in(value, field, range_text(0.0, hi, False, math.isinf(hi), unit), error)
    if v < 0:
        raise error(f"{field} = {_shown(v)}{_unit(unit)} must be >= 0 (allowed range "
                    f"{range_text(0.0, hi, False, math.isinf(hi), unit)})")
    if v > hi:
        raise error(f"{field} = {_shown(v)}{_unit(unit)} is outside the allowed range "
                    f"{range_text(0.0, hi, False, False, unit)}")
    return v


def integer(value, field: str, lo: int, hi: int, error: type[ConfigError] = ConfigError) -> int:
    """A whole number in [lo, hi] (floats with a fractional part and bools are refused)."""
    if isinstance(value, bool):
        raise error(f"{field} = {value!r} must be a whole number in [{lo}, {hi}]")
    if isinstance(value, (float, np.floating)):
        if not (math.isfinite(value) and float(value).is_integer()):
            raise error(f"{field} = {value!r} must be a whole number in [{lo}, {hi}]")
        value = int(value)
    if not isinstance(value, (int, np.integer)):
        raise error(f"{field} = {value!r} must be a whole number in [{lo}, {hi}]")
    v = int(value)
    if not lo <= v <= hi:
        raise error(f"{field} = {v} is outside the allowed range [{lo}, {hi}]")
    return v


def choice(value, field: str, allowed: Sequence[str], error: type[ConfigError] = ConfigError) -> str:
    """One of ``allowed`` (a string), with the nearest allowed name in the message."""
    if not isinstance(value, str) or value not in allowed:
        import difflib

        close = difflib.get_close_matches(str(value), list(allowed), n=1)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        raise error(f"{field} = {value!r} is not allowed{hint} (allowed: {', '.join(allowed)})")
    return value


def boolean(value, field: str, error: type[ConfigError] = ConfigError) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise error(f"{field} = {value!r} must be true or false")
    return bool(value)


def vector(value, field: str, n: int, *, bound: float = math.inf, unit: str = "",
           error: type[ConfigError] = ConfigError) -> np.ndarray:
    """A list of ``n`` finite numbers, each with ``|x| <= bound``."""
    if not isinstance(value, (list, tuple, np.ndarray)) or len(value) != n:
        raise error(f"{field} must be a list of {n} numbers; got {value!r}")
    out = np.array([finite(x, f"{field}[{i}]", error) for i, x in enumerate(value)])
    for i, x in enumerate(out):
        if abs(x) > bound:
            raise error(f"{field}[{i}] = {x:g}{_unit(unit)} is outside the allowed range "
                        f"{range_text(-bound, bound, unit=unit)}")
    return out


def inertia_matrix(values) -> np.ndarray:
    """3x3 matrix from [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] (kg m^2)."""
    Ixx, Iyy, Izz, Ixy, Ixz, Iyz = (float(v) for v in values)
    return np.array([[Ixx, Ixy, Ixz], [Ixy, Iyy, Iyz], [Ixz, Iyz, Izz]], dtype=float)


def inertia(values, field: str, *, allow_zero: bool = False, bound: float = 1e9,
            error: type[ConfigError] = ConfigError) -> np.ndarray:
    """A rotational inertia [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] (kg m^2) of a real rigid body.

    Positive definite (or all zero where allowed), each entry within
    ``+-bound``, and satisfying the triangle inequality of the principal
    moments. The eigenvalues are computed on the tensor scaled to unit size,
    so huge entries cannot overflow.
    """
    v = vector(values, field, 6, bound=bound, unit="kg m^2", error=error)
    if allow_zero and not np.any(v):
        return v
    scale = float(np.max(np.abs(v)))
    if scale == 0.0:
        raise error(f"{field} = {v.tolist()} kg m^2 is zero; every principal moment must be > 0")
    eig = np.linalg.eigvalsh(inertia_matrix(v / scale))
    if eig[0] <= 1e-12:
        raise error(
            f"{field} = {v.tolist()} kg m^2 is not positive definite (principal moments "
            f"{np.round(eig * scale, 9).tolist()}); every principal moment must be > 0")
    a, b, c = eig
    if c > a + b + 1e-9:
        raise error(
            f"{field} = {v.tolist()} kg m^2 breaks the triangle inequality: largest principal "
            f"moment {c * scale:.6g} > sum of the other two {(a + b) * scale:.6g} (no rigid body has this inertia)")
    return v
