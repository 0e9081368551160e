"""A number quoted in README.md or docs/ stands in a marked span naming its source, and matches a fresh value.

The marker (docs/architecture.md, "Numbers in prose")::

    <!-- value: <SOURCE>:<ARGUMENT>:<KEY.PATH> -->NUMBER<!-- /value -->

``SOURCE`` is a key of :data:`SOURCES` with its argument (``modal:paper_k1``), ``KEY.PATH`` a dotted path into
what it returns (list indices as numbers). The quote must equal the fresh value rounded to the digits written.
"""

import math
import re
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MARK = re.compile(r"<!--\s*value:\s*(?P<source>[\w.-]+):(?P<arg>[\w.-]*):(?P<path>[\w.]+)\s*-->"
                  r"(?P<number>[^<]*)<!--\s*/value\s*-->")


@cache
def _modal(scenario: str) -> dict:
    from antenna_drake.analysis.modal import modal_analysis
    from antenna_drake.config.scenario import load_scenario

    s = load_scenario(scenario)
    r = modal_analysis(s, s.home_pose, method="rigid_loop")
    return {"frequencies_hz": [float(f) for f in r.frequencies_hz]}


@cache
def _scenario(name: str) -> dict:
    import dataclasses

    from antenna_drake.config.scenario import load_scenario

    return dataclasses.asdict(load_scenario(name))


#: Source name -> function of its argument returning a JSON-like value (quick to compute: seconds).
SOURCES = {
    "modal": _modal,  # the locked-actuator modes at home (rigid loop), Hz
    "scenario": _scenario,  # a field of a shipped scenario
}


def _lookup(value, path: str):
    for part in path.split("."):
        value = value[int(part)] if isinstance(value, list | tuple) else value[part]
    return value


def _matches(quoted: str, fresh: float) -> bool:
    """The quote is the fresh value rounded to the digits written (``22.7`` for 22.68..., ``1.2e7``)."""
    text = quoted.strip().replace(",", "")
    q = float(text)
    mantissa = text.lower().split("e")[0]
    exponent = int(text.lower().split("e")[1]) if "e" in text.lower() else 0
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    half_step = 0.5 * 10.0 ** (exponent - decimals)
    return math.isfinite(fresh) and abs(fresh - q) <= half_step * (1 + 1e-9)


def check_quotes(text: str, where: str) -> list[str]:
    """One message per marked number in ``text`` that does not match its source."""
    bad = []
    for m in MARK.finditer(text):
        line = text.count("\n", 0, m.start()) + 1
        src = SOURCES.get(m["source"])
        if src is None:
            bad.append(f"{where}:{line}: unknown source {m['source']!r} (known: {', '.join(SOURCES)})")
            continue
        fresh = float(_lookup(src(m["arg"]), m["path"]))
        if not _matches(m["number"], fresh):
            bad.append(f"{where}:{line}: quotes {m['number'].strip()} for {m['source']}:{m['arg']}:{m['path']}, "
                       f"the source gives {fresh:.6g}")
    return bad


def _documents():
    return [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


@pytest.mark.parametrize("path", _documents(), ids=lambda p: p.name)
def test_every_quoted_number_matches_its_source(path):
    assert not check_quotes(path.read_text(), str(path.relative_to(ROOT)))


def test_a_quote_that_no_longer_matches_fails_naming_file_line_and_fresh_value():
    f1 = _modal("paper_k1")["frequencies_hz"][0]
    good = f"mode 1 is <!-- value: modal:paper_k1:frequencies_hz.0 -->{f1:.1f}<!-- /value --> Hz"
    assert check_quotes(good, "x.md") == []
    stale = f"a line\nmode 1 is <!-- value: modal:paper_k1:frequencies_hz.0 -->{f1 + 0.2:.1f}<!-- /value --> Hz"
    (msg,) = check_quotes(stale, "x.md")
    assert msg.startswith("x.md:2: quotes") and f"{f1:.6g}" in msg
    k = _scenario("paper_k1")["legs"]["stiffness_n_per_m"]
    assert check_quotes(f"<!-- value: scenario:paper_k1:legs.stiffness_n_per_m -->{k:.3g}<!-- /value -->", "y") == []
    assert check_quotes("<!-- value: nowhere:x:y -->1<!-- /value -->", "z")[0].endswith("(known: modal, scenario)")


def test_rounding_rule():
    assert _matches("22.7", 22.68) and not _matches("22.7", 22.64)
    assert _matches("1.2e7", 1.24e7) and not _matches("1.2e7", 1.26e7)
    assert _matches("3", 3.4) and not _matches("3", 3.6)
