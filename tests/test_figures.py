"""Every figure the package makes, rendered and checked: no text leaves the canvas, nothing covers data or text.

The check (antenna_drake.plots.layout) compares matplotlib's tight bounding boxes of the drawn texts, legends
and data. The figures are caught where they are written (png_bytes), so every figure of a run is checked.
"""

from __future__ import annotations

import matplotlib
import numpy as np
import pytest

from antenna_drake.plots import common
from antenna_drake.plots.layout import layout_problems


@pytest.fixture
def checked_figures(monkeypatch):
    """Records (title, problems) of every figure written through antenna_drake.plots.common.png_bytes."""
    seen: list[tuple[str, list[str]]] = []
    original = common.png_bytes

    def checking(fig, dpi: int = 110) -> bytes:
        titles = [ax.get_title() for ax in fig.axes if ax.get_title()]
        name = fig._suptitle.get_text() if fig._suptitle is not None else (titles[0] if titles else "untitled")
        seen.append((name, layout_problems(fig)))
        return original(fig, dpi)

    monkeypatch.setattr(common, "png_bytes", checking)
    return seen


def test_layout_check_finds_a_cut_label_and_a_legend_on_the_data():
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(3, 2))
    x = np.linspace(0, 1, 50)
    ax.plot(x, np.ones_like(x), label="flat line through the legend")
    ax.legend(loc="center")
    ax.set_ylabel("a label far too long for so small a figure to hold it " * 2)
    problems = layout_problems(fig)
    assert any("leaves the canvas" in p for p in problems)
    assert any("covers the line" in p for p in problems)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(4, 3))
    ax.plot(x, x ** 2, label="parabola")
    ax.legend(loc="upper left")
    ax.set_xlabel("x")
    fig.tight_layout()
    assert layout_problems(fig) == []
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(4, 3))
    ax.barh([0], [2.0], label="one bar")
    ax.legend(loc="center")
    fig.tight_layout()
    assert any("covers the patch" in p for p in layout_problems(fig))
    plt.close(fig)


@pytest.mark.slow
def test_every_figure_of_reproduce_is_clean(tmp_path, checked_figures):
    from antenna_drake.paper import reproduce

    assert matplotlib.get_backend().lower() == "agg"
    reproduce.run(reproduce.ReproduceOptions(out=tmp_path / "r", short=True, progress=False))
    pngs = sorted(p.name for p in (tmp_path / "r").glob("*.png"))
    assert len(checked_figures) == len(pngs) >= 14
    bad = {name: problems for name, problems in checked_figures if problems}
    assert not bad, "\n".join(f"{n}: {p}" for n, ps in bad.items() for p in ps)


@pytest.fixture(scope="module")
def short_run():
    from antenna_drake.config.scenario import load_scenario
    from antenna_drake.control.simulate import SimulationConfig, simulate_closed_loop

    return simulate_closed_loop(load_scenario("paper_10t"), "paper", SimulationConfig(duration_s=0.3))


@pytest.mark.slow
def test_simulate_figures_are_clean_and_state_load_and_force_limit(short_run):
    import matplotlib.pyplot as plt

    from antenna_drake.plots import control as pc

    figs = {"tracking": pc.plot_tracking_error(short_run), "forces": pc.plot_actuator_forces(short_run),
            "side by side": pc.plot_tracking_errors_side_by_side([short_run, short_run], ["a", "b"])}
    for name, fig in figs.items():
        assert layout_problems(fig) == [], name
    title = figs["forces"].axes[0].get_title()
    assert "payload 10 t" in title and "force limit" in title  # the limit drawn (legend) or named as off scale
    assert "payload 10 t" in figs["tracking"].axes[0].get_title()
    for fig in figs.values():
        plt.close(fig)


@pytest.mark.slow
def test_bode_phase_is_referenced_at_minus_180():
    import matplotlib.pyplot as plt

    from antenna_drake.plots.common import phase_referenced_at_minus_180
    from antenna_drake.plots.control import plot_loop_bode

    f = np.geomspace(0.1, 400.0, 300)
    L = 50.0 / (1j * f * (1 + 1j * f / 20.0)) * np.exp(-1j * 2 * np.pi * f * 1e-3)  # integrator, lag, delay
    k = int(np.argmin(np.abs(np.abs(L) - 1.0)))
    phase = np.degrees(np.unwrap(np.angle(L))) + 360.0  # the same curve, one turn up (as unwrap may leave it)
    shifted = phase_referenced_at_minus_180(phase, k)
    assert -360.0 < shifted[k] <= 0.0 and shifted[0] == pytest.approx(-90.0, abs=1.0)
    fig = plot_loop_bode({"test loop": {"frequency_hz": f, "magnitude_db": 20 * np.log10(np.abs(L)),
                                        "phase_deg": phase}}, {"test loop": {"phase_margin_hz": f[k]}}, "title")
    lines = [ln for ln in fig.axes[1].get_lines() if ln.get_label() == "-180 deg (phase crossover)"]
    assert len(lines) == 1 and lines[0].get_ydata()[0] == -180.0
    assert layout_problems(fig) == []
    plt.close(fig)


def test_force_titles_say_what_the_platform_carries():
    from types import SimpleNamespace

    from antenna_drake.plots.forces import load_title

    assert load_title(SimpleNamespace(load_kg=10000.0, payload_kg=12249.0)) == "load 10 t (12.25 t on the platform)"
    assert load_title(SimpleNamespace(load_kg=10000.0, payload_kg=10000.0)) == "load 10 t"
