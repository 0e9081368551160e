"""Two-line element sets (TLE): parsing with format and checksum checks, epoch age, sample files.

A file holds one or more element sets, each two lines (``1 ...``, ``2 ...``) optionally preceded by a
name line (the "three-line" form); blank lines and lines starting with ``#`` are comments. Every data line is checked before anything is propagated:

* length 69 characters (trailing blanks are ignored), line number ``1`` or ``2`` in column 1;
* the fixed-column fields (NORAD's format) parse as numbers where numbers belong;
* the checksum in column 69: the sum of the digits of columns 1-68, each ``-`` counting 1, modulo 10;
* both lines name the same catalogue number.

A violation raises :class:`TleError` naming the file, the line and the column.

Epoch age
---------
SGP4's accuracy decays with the distance from the epoch (for low orbits roughly a kilometre a day,
mostly along the track). :func:`check_epoch_age` compares ``|t - epoch|`` with two limits that depend on
the orbit (:data:`AGE_LIMITS_DAYS`): beyond the warning age the elements are used with a warning that
says how old they are; beyond the hard limit they are refused.
"""

from __future__ import annotations

import dataclasses
import datetime as dt
import os
import stat
from importlib import resources
from pathlib import Path

#: Mean motion above which an orbit counts as near-Earth ("LEO"), rev/day (period below 225 min, SGP4's split).
NEAR_EARTH_MEAN_MOTION_REV_PER_DAY = 6.4
#: (warn beyond, refuse beyond) epoch ages in days, for near-Earth and for deep-space orbits.
AGE_LIMITS_DAYS = {"near_earth": (14.0, 60.0), "deep_space": (30.0, 180.0)}
#: The sample element sets shipped with the package (name -> file in antenna_drake/data).
SAMPLE_TLES = {"iss": "iss.tle", "goes16": "goes16.tle"}


class TleError(ValueError):
    """A malformed element set: the message names the file, line and column."""


@dataclasses.dataclass(frozen=True)
class Tle:
    """One element set as read (the two data lines are kept verbatim for SGP4)."""

    name: str
    line1: str
    line2: str
    catalog_number: int
    epoch_utc: dt.datetime
    inclination_deg: float
    eccentricity: float
    mean_motion_rev_per_day: float
    source: str = ""

    @property
    def regime(self) -> str:
        """``near_earth`` or ``deep_space`` (SGP4's split at a 225-minute period)."""
        return "near_earth" if self.mean_motion_rev_per_day >= NEAR_EARTH_MEAN_MOTION_REV_PER_DAY else "deep_space"

    def satrec(self):
        """The ``sgp4`` library's satellite record (WGS72 constants, as the elements are fitted)."""
        from sgp4.api import WGS72, Satrec

        return Satrec.twoline2rv(self.line1, self.line2, WGS72)


def checksum(line: str) -> int:
    """TLE checksum of columns 1-68: digits summed, ``-`` counts 1, modulo 10."""
    return sum(int(c) if c.isdigit() else (1 if c == "-" else 0) for c in line[:68]) % 10


# (first column, last column (1-based, inclusive), field name, kind) of the numeric fields.
_LINE1_FIELDS = ((3, 7, "catalog number", "int"), (19, 20, "epoch year", "int"), (21, 32, "epoch day", "float"),
                 (34, 43, "first derivative of mean motion", "float"), (45, 52, "second derivative", "exp"),
                 (54, 61, "BSTAR drag term", "exp"), (63, 63, "ephemeris type", "int"),
                 (65, 68, "element set number", "int"), (69, 69, "checksum", "int"))
_LINE2_FIELDS = ((3, 7, "catalog number", "int"), (9, 16, "inclination", "float"),
                 (18, 25, "right ascension of the ascending node", "float"), (27, 33, "eccentricity", "int"),
                 (35, 42, "argument of perigee", "float"), (44, 51, "mean anomaly", "float"),
                 (53, 63, "mean motion", "float"), (64, 68, "revolution number", "int"), (69, 69, "checksum", "int"))


def _field(where: str, line: str, spec) -> float:
    a, b, name, kind = spec
    text = line[a - 1:b]
    s = text.strip()
    try:
        if kind == "int":
            return float(int(s)) if s else 0.0
        if kind == "float":
            return float(s)
        # "exp": implied decimal point and exponent, e.g. " 10270-3" = 0.10270e-3
        body = s.replace(" ", "")
        if body in ("", "0", "00000-0", "00000+0", "-00000-0", "+00000-0"):
            return 0.0
        sign = -1.0 if body[0] == "-" else 1.0
        body = body.lstrip("+-")
        mant, exp = body[:-2], body[-2:]
        return sign * float("0." + mant) * 10.0 ** int(exp)
    except (ValueError, IndexError):
        raise TleError(f"{where}, columns {a}-{b}: {name} {text!r} is not a number") from None


def _check_line(where: str, line: str, number: int) -> list[float]:
    if len(line) != 69:
        col = len(line) + 1 if len(line) < 69 else 70
        raise TleError(f"{where}, column {col}: a TLE line has 69 characters, this one {len(line)}")
    if line[0] != str(number):
        raise TleError(f"{where}, column 1: expected line number {number}, found {line[0]!r}")
    if line[1] != " ":
        raise TleError(f"{where}, column 2: expected a blank, found {line[1]!r}")
    fields = _LINE1_FIELDS if number == 1 else _LINE2_FIELDS
    values = [_field(where, line, f) for f in fields]
    want = checksum(line)
    if not line[68].isdigit() or int(line[68]) != want:
        raise TleError(f"{where}, column 69: checksum {line[68]!r} does not match the line's {want} "
                       "(digits of columns 1-68 summed, '-' counting 1, modulo 10)")
    return values


def _epoch(year2: float, day: float) -> dt.datetime:
    year = int(year2) + (1900 if year2 >= 57 else 2000)
    return dt.datetime(year, 1, 1, tzinfo=dt.UTC) + dt.timedelta(days=day - 1.0)


def parse_tle_text(text: str, source: str = "<text>") -> list[Tle]:
    """Every element set in ``text`` (2- or 3-line form); :class:`TleError` names the first bad line and column."""
    raw = text.splitlines()
    lines = [(i + 1, r.rstrip()) for i, r in enumerate(raw) if r.strip() and not r.lstrip().startswith("#")]
    out: list[Tle] = []
    k = 0
    while k < len(lines):
        no, line = lines[k]
        name = ""
        if not line.startswith("1 "):
            if line.startswith("2 "):
                raise TleError(f"{source} line {no}, column 1: line 2 of an element set without its line 1")
            name = line.strip()
            if name.startswith("0 "):
                name = name[2:].strip()
            k += 1
            if k >= len(lines):
                raise TleError(f"{source} line {no}: a name line '{name}' with no element set after it")
            no, line = lines[k]
            if not line.startswith("1"):
                raise TleError(f"{source} line {no}, column 1: expected line 1 of the element set '{name}', "
                               f"found {line[:1]!r}")
        if k + 1 >= len(lines):
            raise TleError(f"{source} line {no}: line 1 without its line 2")
        no2, line2 = lines[k + 1]
        v1 = _check_line(f"{source} line {no}", line, 1)
        v2 = _check_line(f"{source} line {no2}", line2, 2)
        if int(v1[0]) != int(v2[0]):
            raise TleError(f"{source} line {no2}, columns 3-7: catalogue number {int(v2[0])} differs from line 1's "
                           f"{int(v1[0])}")
        if not 0.0 <= v2[1] <= 180.0:
            raise TleError(f"{source} line {no2}, columns 9-16: inclination {v2[1]:g} deg is outside [0, 180]")
        if not v2[6] > 0.0:
            raise TleError(f"{source} line {no2}, columns 53-63: mean motion {v2[6]:g} rev/day must be > 0")
        if not 1.0 <= v1[2] < 367.0:
            raise TleError(f"{source} line {no}, columns 21-32: epoch day {v1[2]:g} is outside [1, 367)")
        out.append(Tle(name or f"NORAD {int(v1[0])}", line, line2, int(v1[0]), _epoch(v1[1], v1[2]), v2[1],
                       v2[3] * 1e-7, v2[6], source))
        k += 2
    if not out:
        raise TleError(f"{source}: no element set found (two lines starting '1 ' and '2 ', optionally after a name)")
    return out


def sample_tle_path(name: str) -> Path:
    """Path of a shipped sample element set (:data:`SAMPLE_TLES`)."""
    if name not in SAMPLE_TLES:
        raise KeyError(f"sample TLE '{name}' is unknown; shipped: {', '.join(SAMPLE_TLES)}")
    return Path(str(resources.files("antenna_drake.data") / SAMPLE_TLES[name]))


#: Largest TLE file read, bytes (a whole public catalogue is a few MB).
MAX_TLE_BYTES = 64 * 2**20


def load_tle_file(path_or_sample: str | Path) -> list[Tle]:
    """Element sets of a file, or of a shipped sample by name (``iss``, ``goes16``)."""
    p = Path(path_or_sample)
    if not p.exists() and str(path_or_sample) in SAMPLE_TLES:
        p = sample_tle_path(str(path_or_sample))
    try:
        st = os.stat(p)
        if not stat.S_ISREG(st.st_mode):  # a FIFO's reader waits for a writer, a device may never end
            raise TleError(f"{p}: is not a regular file (a folder, FIFO, socket or device); give a TLE text file")
        if st.st_size > MAX_TLE_BYTES:
            raise TleError(f"{p}: {st.st_size} bytes is larger than the limit of {MAX_TLE_BYTES} bytes")
        text = p.read_text(encoding="utf-8", errors="strict")
    except FileNotFoundError:
        raise TleError(f"{p}: no such file (or a shipped sample: {', '.join(SAMPLE_TLES)})") from None
    except (OSError, UnicodeDecodeError) as e:
        raise TleError(f"{p}: cannot be read as text: {e}") from None
    return parse_tle_text(text, str(p))


@dataclasses.dataclass(frozen=True)
class EpochAge:
    """How far a time lies from an element set's epoch, and what that means for the propagation."""

    age_days: float  # |t - epoch|, days
    warn_days: float
    limit_days: float

    @property
    def status(self) -> str:
        """``ok``, ``old`` (used, with a warning) or ``expired`` (refused)."""
        return "expired" if self.age_days > self.limit_days else "old" if self.age_days > self.warn_days else "ok"


def check_epoch_age(tle: Tle, t_utc: dt.datetime) -> EpochAge:
    """The epoch age at ``t_utc`` against :data:`AGE_LIMITS_DAYS` for the element set's orbit."""
    warn, limit = AGE_LIMITS_DAYS[tle.regime]
    age = abs((t_utc - tle.epoch_utc).total_seconds()) / 86400.0
    return EpochAge(age, warn, limit)
