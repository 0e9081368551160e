"""linearize --closed-loop --loop-break: the loop transfer L in every format, read by python-control and Octave.

The margins, poles and gains found from the files by outside tools are compared with antenna-drake's own loop
analysis (antenna_drake.loop_analysis.loop), which evaluates the unscaled matrices by another route.
"""

from __future__ import annotations

import re
import shutil
import subprocess

import control
import numpy as np
import pytest

from antenna_drake.cli import main
from antenna_drake.config.scenario import load_scenario
from antenna_drake.loop_analysis import linear_model as lm
from antenna_drake.loop_analysis import loop as lp
from antenna_drake.loop_analysis.loop_transfer import parse_loop_break

LEG = 2  # one-based, as loop reports worst_leg


@pytest.fixture(scope="module")
def loop_ref():
    cl, ctx, _ = lp.build_loop_model(load_scenario("paper_k1"))
    return lp.discrete_loop(cl, ctx)


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    folder = tmp_path_factory.mktemp("loop_export")
    files = {}
    for ext in lm.FORMATS:
        files[ext] = folder / f"L{LEG}{ext}"
        assert main(["linearize", "--closed-loop", "--loop-break", f"leg{LEG}", "--out", str(files[ext])]) == 0
    files["drives"] = folder / "L_drives.npz"
    assert main(["linearize", "--closed-loop", "--loop-break", "drives", "--out", str(files["drives"])]) == 0
    files["closed"] = folder / "closed.mat"
    assert main(["linearize", "--closed-loop", "--out", str(files["closed"])]) == 0
    return files


def _ss(d) -> control.StateSpace:
    A = np.atleast_2d(np.asarray(d["A"], float))
    n = A.shape[0]
    B = np.asarray(d["B"], float).reshape(n, -1)
    C = np.asarray(d["C"], float).reshape(-1, n)
    D = np.asarray(d["D"], float).reshape(C.shape[0], B.shape[1])
    return control.ss(A, B, C, D, float(np.asarray(d["Ts"]).ravel()[0]))


def _names(x) -> list[str]:
    return [str(v) for v in np.asarray(x, dtype=object).ravel()]


def _response(A, B, C, T, f_hz):
    """C (zI - A)^-1 B at z = exp(j 2 pi f T) by direct solves (independent of the loop module's Schur form)."""
    n = A.shape[0]
    return np.array([C @ np.linalg.solve(np.exp(2j * np.pi * f * T) * np.eye(n) - A, B) for f in f_hz])


def test_loop_break_values():
    assert parse_loop_break("drives") is None and parse_loop_break("leg1") == 0 and parse_loop_break("LEG6") == 5
    for bad in ("leg0", "leg7", "legs", "2", "drive"):
        with pytest.raises(ValueError, match="drives, leg1 ... leg6"):
            parse_loop_break(bad)


@pytest.mark.slow
def test_every_format_holds_the_same_scaled_loop_with_named_states(exported, loop_ref):
    models = {ext: lm.load(exported[ext]) for ext in lm.FORMATS}
    ref = models[".npz"]
    for ext, d in models.items():
        for k in ("A", "B", "C", "D", "state_scaling"):
            np.testing.assert_array_equal(np.asarray(d[k], float).ravel(), np.asarray(ref[k], float).ravel(),
                                          err_msg=f"{ext} {k}")
        for k in ("InputName", "OutputName", "StateName", "state_units"):
            assert _names(d[k]) == _names(ref[k]), (ext, k)
    # the file's states are the loop's physical states scaled by powers of ten: S A_file S^-1 is the loop's A
    A, b, c, _ = lp.leg_loop(loop_ref, LEG - 1)
    s = np.asarray(ref["state_scaling"], float)
    np.testing.assert_allclose(np.log10(s), np.round(np.log10(s)), atol=1e-12)
    np.testing.assert_allclose(ref["A"] * s[:, None] / s[None, :], A, rtol=1e-12, atol=1e-12 * np.abs(A).max())
    assert np.abs(ref["A"]).max() < 1e-2 * np.abs(A).max()  # the scaling brings the entries closer together
    # one-based, unit-annotated names for every signal and state, as ss(..., 'StateName', ...) takes them
    names = _names(ref["StateName"])
    assert len(names) == A.shape[0] == len(set(names))
    assert all(re.fullmatch(r"\S+ \[[^\]]+\]", n) for n in names)
    assert not any(re.search(r"_0\b", n) for n in names)
    assert _names(ref["InputName"]) == [f"drive_command_{LEG} [N]"]
    assert _names(ref["OutputName"]) == [f"negated_force_command_{LEG} [N]"]
    assert "drive_force_1 [" in " ".join(names) and "controller_force_command_1 [N]" in names


def test_closed_loop_file_states_where_the_wind_acts(exported):
    d = lm.load(exported["closed"])
    dist = d["disturbance_inputs"]
    inputs = _names(d["InputName"])
    first = int(np.asarray(dist["inputs"]).ravel()[0])
    assert inputs[first - 1] == "disturbance_force_x [N]" and inputs[first + 2] == "disturbance_moment_x [N m]"
    np.testing.assert_allclose(np.asarray(dist["point_p_CCp_P_m"], float).ravel(),
                               np.asarray(d["operating_point"]["center_of_pressure_m"], float).ravel())
    assert "world" in str(dist["force_axes"]) and "centre of pressure" in str(dist["description"])


def test_closed_loop_dc_gain_from_python_control_equals_the_unscaled_loop(exported, loop_ref):
    """The disturbance-to-pose DC gain of the scaled file (python-control) equals the loop's own matrices."""
    d = lm.load(exported["closed"])
    sys = _ss(d)
    A, B_w, _, C_pose, _ = loop_ref.matrices()
    first = int(np.asarray(d["disturbance_inputs"]["inputs"]).ravel()[0]) - 1
    rows = [_names(d["OutputName"]).index(f"platform_{a} [rad]") for a in ("roll", "pitch", "yaw")]
    from antenna_drake.loop_analysis.linearization import wrench_from_force_at

    W = wrench_from_force_at(np.asarray(d["operating_point"]["center_of_pressure_m"], float).ravel())
    ours = (C_pose @ np.linalg.solve(np.eye(A.shape[0]) - A, B_w @ W))[3:]
    pc = np.asarray(control.dcgain(sys))[rows][:, first:first + 6]
    np.testing.assert_allclose(pc, ours, rtol=1e-6, atol=1e-9 * np.abs(ours).max())


def test_drives_loop_closes_to_the_closed_loop_and_to_each_legs_loop(exported, loop_ref):
    d = lm.load(exported["drives"])
    L6 = _ss(d)
    assert (L6.ninputs, L6.noutputs) == (6, 6)
    z_pc = control.feedback(L6, np.eye(6)).poles()
    z_ref = np.linalg.eigvals(loop_ref.matrices()[0])
    big = lambda z: np.sort(np.abs(z[np.abs(z) > 1e-3]))  # noqa: E731 - the delay line's zeros are defective
    np.testing.assert_allclose(big(z_pc), big(z_ref), rtol=1e-8)
    # closing the other five loops of the 6 x 6 L gives leg LEG's loop
    k = LEG - 1
    others = [i for i in range(6) if i != k]
    f = np.array([0.5, 5.0, 21.0, 70.0, 300.0])
    H6 = _response(np.asarray(d["A"]), np.asarray(d["B"]), np.asarray(d["C"]), float(d["Ts"]), f)
    A, b, c, _ = lp.leg_loop(loop_ref, k)
    H1 = _response(A, b, c, loop_ref.T, f)[:, 0, 0]
    for j in range(f.size):
        H = H6[j]
        Hoo = H[np.ix_(others, others)]
        closed = H[k, k] - H[k, others] @ np.linalg.solve(np.eye(5) + Hoo, H[others, k])
        assert closed == pytest.approx(H1[j], rel=1e-7)


@pytest.mark.slow
@pytest.mark.parametrize("ext", lm.FORMATS)
def test_python_control_margins_of_the_file_are_the_loops(exported, loop_ref, ext):
    d = lm.load(exported[ext])
    L = _ss(d)
    ours = lp.margins(loop_ref, LEG - 1)
    f = np.asarray(d["loop_break"]["frequency_hz"], float).ravel()[::8]  # the file's grid, every 8th point
    w = 2 * np.pi * f
    gm, pm, sm, wpc, wgc, _ = control.stability_margins(control.frd(L, w))
    assert 20 * np.log10(gm) == pytest.approx(ours["gain_margin_db"], rel=1e-4)
    assert wpc / (2 * np.pi) == pytest.approx(ours["gain_margin_hz"], rel=1e-4)
    assert pm == pytest.approx(ours["phase_margin_deg"], rel=1e-4)
    assert wgc / (2 * np.pi) == pytest.approx(ours["phase_margin_hz"], rel=1e-4)
    # the balanced disk margin on the same grid: alpha = 1 / max |S - 1/2| (skew 0), S from direct solves
    alpha, *_ = control.disk_margins(L, w)
    A, b, c, _ = lp.leg_loop(loop_ref, LEG - 1)
    S = 1.0 / (1.0 + _response(A, b, c, loop_ref.T, f)[:, 0, 0])
    assert alpha == pytest.approx(1.0 / np.abs(S - 0.5).max(), rel=1e-6)
    # the closed loop feedback(L, 1) has the loop's poles
    z_pc = control.feedback(L, 1).poles()
    z = np.linalg.eigvals(loop_ref.matrices()[0])
    np.testing.assert_allclose(np.abs(z_pc).max(), np.abs(z).max(), rtol=1e-9)
    assert d["loop_break"]["margins_by_antenna_drake_loop"][f"leg{LEG}"]["gain_margin_db"] == \
        pytest.approx(ours["gain_margin_db"], rel=1e-12)


OCTAVE = shutil.which("octave-cli")
#: Margins from the exported file in Octave: ss with the stored names, then crossovers of its frequency response
#: refined by fzero (the control package's margin() goes through tfdata polynomials; see docs/exports.md).
OCTAVE_SCRIPT = r"""
pkg load control
load('{path}');
sys = ss(A, B, C, D, Ts, 'InputName', InputName, 'OutputName', OutputName, 'StateName', StateName);
f = logspace(-2, log10(0.4999 / Ts), 1000);
H = squeeze(freqresp(sys, 2 * pi * f));
Lf = @(x) squeeze(freqresp(sys, 2 * pi * x));
k = find(sign(imag(H(1:end-1))) ~= sign(imag(H(2:end))) & real(H(1:end-1)) < 0);
fpc = arrayfun(@(j) fzero(@(x) imag(Lf(x)), [f(j) f(j+1)]), k);
gm_db = -20 * log10(abs(arrayfun(Lf, fpc)));
k = find(sign(abs(H(1:end-1)) - 1) ~= sign(abs(H(2:end)) - 1));
fgc = arrayfun(@(j) fzero(@(x) abs(Lf(x)) - 1, [f(j) f(j+1)]), k);
pm = mod(arg(arrayfun(Lf, fgc)) * 180 / pi + 180, 360);
[~, i] = min(abs(gm_db)); [pm_min, j] = min(pm);
printf('gm_db %.12g\ngm_hz %.12g\npm_deg %.12g\npm_hz %.12g\n', gm_db(i), fpc(i), pm_min, fgc(j));
printf('closed_max_abs_z %.12g\n', max(abs(pole(feedback(sys, 1)))));
printf('state_name_1 %s\n', sys.stname{{1}});
"""


@pytest.mark.slow
@pytest.mark.skipif(OCTAVE is None, reason="octave-cli is not installed (make test installs Debian's octave)")
def test_octave_reads_the_file_and_finds_the_loops_margins(exported, loop_ref, tmp_path):
    script = tmp_path / "margins.m"
    script.write_text(OCTAVE_SCRIPT.format(path=exported[".mat"]))
    r = subprocess.run([OCTAVE, "-q", "--no-gui", str(script)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    got = dict(line.split(" ", 1) for line in r.stdout.strip().splitlines())
    ours = lp.margins(loop_ref, LEG - 1)
    assert float(got["gm_db"]) == pytest.approx(ours["gain_margin_db"], rel=1e-6)
    assert float(got["gm_hz"]) == pytest.approx(ours["gain_margin_hz"], rel=1e-6)
    assert float(got["pm_deg"]) == pytest.approx(ours["phase_margin_deg"], rel=1e-6)
    assert float(got["pm_hz"]) == pytest.approx(ours["phase_margin_hz"], rel=1e-6)
    z = np.linalg.eigvals(loop_ref.matrices()[0])
    assert float(got["closed_max_abs_z"]) == pytest.approx(np.abs(z).max(), rel=1e-9)
    assert got["state_name_1"] == _names(lm.load(exported[".mat"])["StateName"])[0]


def test_loop_break_needs_the_closed_loop_and_a_valid_leg(tmp_path, capsys):
    out = tmp_path / "L.mat"
    assert main(["linearize", "--loop-break", "leg1", "--out", str(out)]) == 2
    assert "applies to --closed-loop only" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:
        main(["linearize", "--closed-loop", "--loop-break", "leg9", "--out", str(out)])
    assert e.value.code == 2 and "drives, leg1 ... leg6" in capsys.readouterr().err
    assert not out.exists()
