"""The paper's Table 2 force study: roll and pitch swings of 20 deg, without and with a 10 t load.

The paper states the amplitude and the load mass only. Two readings are
implemented, each named and never mixed:

``load_semantics="replace"`` (the first reading, hypothesis H0 of
:mod:`antenna_drake.paper.hypotheses`): "no load" is the scenario's payload
(for ``paper_k1``: none, the Table 1 masses alone) and "10 t" *replaces* it
(:func:`antenna_drake.loads.replace_payload_mass`; from a payload-free
scenario the default block, centre of mass 0.5 m above C).

``load_semantics="add"`` (hypotheses H1 and H2): "no load" is the scenario's
payload (for ``paper_calibrated``: the modal payload fitted to Table 3), and
the 10 t are *added* to it as a uniform block whose centre of mass is
``load_com_height_m`` above C (:func:`antenna_drake.loads.add_load`).

Which swing (``shape``, period) and which reading the shipped study uses is
said in :data:`SHIPPED` and in the report, with the evidence.
"""

from __future__ import annotations

import dataclasses

from antenna_drake import motion
from antenna_drake.config.scenario import Scenario, load_scenario
from antenna_drake.loads import add_load, block_load, replace_payload_mass
from antenna_drake.paper import values as pv

LOAD_SEMANTICS = ("replace", "add")


@dataclasses.dataclass(frozen=True)
class Table2Setup:
    """How the Table 2 study is run (every field an assumption; see :mod:`antenna_drake.paper.hypotheses`)."""

    # Scenario of the "no load" case (shipped name).
    scenario: str = "paper_k1"
    # "replace" or "add" (module docstring).
    load_semantics: str = "replace"
    # Swing shape, "sine" or "ramp" (antenna_drake.motion).
    shape: str = "sine"
    # Swing period T, s.
    period_s: float = motion.DEFAULT_PERIOD_S
    # Centre-of-mass height of the added load above C, m (semantics "add"); None: the block's default.
    load_com_height_m: float | None = None
    # Which hypotheses this setup embodies (for labels).
    label: str = "H0: Table 1 masses, 10 t replaces the payload, sine swing"


#: The first reading of the paper (before its hypotheses were tested): kept for the hypothesis comparison.
FIRST_READING = Table2Setup()

#: The study the report ships: the best-supported hypotheses H1-H3 (see antenna_drake.paper.hypotheses).
SHIPPED = Table2Setup(scenario="paper_calibrated", load_semantics="add", shape="ramp", period_s=8.0,
                      load_com_height_m=0.1,
                      label="H1 + H2 + H3: the modal payload as 'no load', the 10 t added near C (centre of mass "
                            "0.1 m above it, range 0-0.2 m), one-way ramps 0 -> 20 deg (T = 8 s, range 4-12 s)")


def load_case_scenario(scenario: Scenario, load_kg: float, semantics: str = "replace",
                       load_com_height_m: float | None = None) -> tuple[Scenario, str]:
    """The scenario of one load case and a sentence saying what was done to the payload."""
    if semantics not in LOAD_SEMANTICS:
        raise ValueError(f"load_semantics = {semantics!r} must be one of {list(LOAD_SEMANTICS)}")
    if semantics == "replace":
        sc, change = replace_payload_mass(scenario, load_kg)
        return sc, f"payload mass set to {load_kg:g} kg ({change.description})"
    if load_kg == 0.0:
        return scenario, f"the scenario's payload ({scenario.payload.mass_kg:g} kg)"
    block = block_load(load_kg, com_height_m=load_com_height_m)
    return add_load(scenario, block), f"{load_kg:g} kg added to the payload: {block.description}"


def paper_row(motion_name: str, load_kg: float, amplitude_deg: float) -> list | None:
    """The paper's Table 2 row for this motion and load (0 or 10 t) at its 20 deg amplitude, else None."""
    if abs(amplitude_deg - pv.TABLE2_SWING_AMPLITUDE_DEG) > 1e-9:
        return None
    return pv.TABLE2_MAX_FORCE_N.get((motion_name, float(load_kg)))


def table2_study(scenario: Scenario, amplitude_deg: float = pv.TABLE2_SWING_AMPLITUDE_DEG,
                 period_s: float = motion.DEFAULT_PERIOD_S, loads_kg=(0.0, pv.TABLE2_LOAD_KG),
                 num_samples: int = motion.DEFAULT_SAMPLES, *, shape: str = "sine", load_semantics: str = "replace",
                 load_com_height_m: float | None = None) -> list[motion.ForceStudyResult]:
    """The four cases of Table 2 (roll and pitch, each without and with the load), the paper's rows attached.

    ``load_kg`` of each result is the load case (0 or 10 t), not the payload mass.
    """
    out = []
    for motion_name in ("roll", "pitch"):
        for m in loads_kg:
            sc, _ = load_case_scenario(scenario, float(m), load_semantics, load_com_height_m)
            r = motion.force_study(sc, motion.SwingProfile(motion_name, amplitude_deg, period_s, shape), None,
                                   num_samples)
            r.load_kg = float(m)
            r.paper_max_force_n = paper_row(motion_name, m, amplitude_deg)
            out.append(r)
    return out


def run_setup(setup: Table2Setup, num_samples: int = motion.DEFAULT_SAMPLES,
              scenario: Scenario | None = None) -> list[motion.ForceStudyResult]:
    """:func:`table2_study` as ``setup`` says (the scenario loaded by name unless given)."""
    s = load_scenario(setup.scenario) if scenario is None else scenario
    return table2_study(s, period_s=setup.period_s, num_samples=num_samples, shape=setup.shape,
                        load_semantics=setup.load_semantics, load_com_height_m=setup.load_com_height_m)
