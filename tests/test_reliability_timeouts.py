"""Every wait has a bound: network waits meet --timeout-s, pacing is limited, signals and readers end every
command with its status at any moment (loopback sockets only)."""

import os
import random
import signal
import socket
import subprocess
import sys
import threading
import time

import pytest

CLI = [sys.executable, "-m", "antenna_drake.cli"]


class SilentServer:
    """A loopback TCP server that accepts every connection and never sends a byte."""

    def __init__(self):
        self.sock = socket.socket()
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(64)
        self.port = self.sock.getsockname()[1]
        self.accepted = 0
        self.conns = []
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _serve(self):
        while True:
            try:
                c, _ = self.sock.accept()
            except OSError:
                return
            self.accepted += 1
            self.conns.append(c)

    def close(self):
        self.sock.close()
        for c in self.conns:
            c.close()


@pytest.fixture
def silent():
    s = SilentServer()
    yield s
    s.close()


def _timed(argv, timeout=120, **kw):
    t0 = time.monotonic()
    r = subprocess.run(CLI + argv, capture_output=True, text=True, timeout=timeout, **kw)
    return r, time.monotonic() - t0


@pytest.mark.slow
@pytest.mark.parametrize("command", [
    ["sweep", "--grid", "roll_deg=0:1:2", "--metrics", "kinematics", "--no-progress", "--out", "{tmp}/s.csv"],
    ["predict", "--study", "table3", "--method", "montecarlo", "--samples", "4"],
], ids=["sweep", "predict"])
def test_a_scheduler_that_accepts_and_never_answers_meets_timeout_s(silent, tmp_path, command):
    argv = [a.replace("{tmp}", str(tmp_path)) for a in command]
    r, wall = _timed([*argv, "--scheduler", f"tcp://127.0.0.1:{silent.port}", "--timeout-s", "2"])
    assert silent.accepted >= 1  # the connection was made; only the answer never came
    assert r.returncode == 2, r.stderr
    assert "did not answer within 2 s (--timeout-s)" in r.stderr and r.stderr.count("\n") == 1, r.stderr
    assert "--scheduler" in r.stderr and "Traceback" not in r.stderr
    # the bound is the timeout plus the start-up of the process, not a wait of its own
    r0, startup = _timed(["info"])
    assert wall < 2 + startup + 15, (wall, startup)
    assert not (tmp_path / "s.csv").exists() and not (tmp_path / ".s.csv.lock").exists()


@pytest.mark.slow
def test_the_connection_itself_is_bounded(silent):
    """The library call: dask_client.connect returns within the timeout against a silent address."""
    import distributed  # noqa: F401 - imported before the clock starts (seconds on a loaded machine)

    from antenna_drake.sweep import dask_client
    from antenna_drake.sweep.errors import SweepSpecError

    t0 = time.monotonic()
    with pytest.raises(SweepSpecError, match=r"did not answer within 1\.5 s"):
        dask_client.connect(f"tcp://127.0.0.1:{silent.port}", None, 1.5)
    assert time.monotonic() - t0 < 1.5 + 2.0  # the timeout and a margin for a loaded machine, not a hang


@pytest.mark.slow
def test_tls_against_a_plain_scheduler_prints_one_line_and_no_del_traceback(tmp_path):
    """A tls:// address of a plain tcp scheduler: one line, exit 2, never a Client.__del__ traceback."""
    from distributed import LocalCluster

    sys.path.insert(0, os.path.dirname(__file__))
    from test_sweep_distributed import _certificates

    c = _certificates(tmp_path)
    sec = tmp_path / "security.yaml"
    sec.write_text(f"tls_ca_file: {c['ca']}\ntls_client_cert: {c['cert']}\ntls_client_key: {c['key']}\n")
    with LocalCluster(n_workers=0, processes=False, protocol="tcp://", host="127.0.0.1", dashboard_address=":0") as lc:
        port = lc.scheduler_address.rsplit(":", 1)[1]
        for k in range(4):  # the traceback came on some attempts only
            r, _ = _timed(["sweep", "--grid", "roll_deg=0:1:2", "--metrics", "kinematics", "--no-progress", "--out",
                           str(tmp_path / f"t{k}.csv"), "--scheduler", f"tls://127.0.0.1:{port}", "--security",
                           str(sec), "--timeout-s", "3"])
            assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
            assert "Traceback" not in r.stderr and "__del__" not in r.stderr and "--scheduler" in r.stderr


def test_pacing_slower_than_a_hundredth_of_real_time_is_refused(tmp_path):
    from antenna_drake.cli import main
    from antenna_drake.config.run import load_run_config
    from antenna_drake.config.validation import ConfigError

    run = tmp_path / "slow.yaml"
    for rate, ok in ((1e-6, False), (0.0099, False), (0.0, True), (0.01, True), (1e6, True)):
        run.write_text(f"duration_s: 0.01\nsimulator_config: {{target_realtime_rate: {rate!r}}}\n")
        if ok:
            assert load_run_config(str(run)).simulator_config.target_realtime_rate == rate
        else:
            with pytest.raises(ConfigError, match=r"simulator_config\.target_realtime_rate = .* outside the allowed"):
                load_run_config(str(run))
    run.write_text("duration_s: 0.01\nsimulator_config: {target_realtime_rate: 1.0e-6}\n")
    assert main(["simulate", "--config", str(run), "--out", str(tmp_path / "never")]) == 2
    assert not (tmp_path / "never").exists()


@pytest.mark.slow
def test_the_slowest_pacing_allowed_still_ends_at_a_signal(tmp_path):
    run = tmp_path / "paced.yaml"
    run.write_text("duration_s: 1.0\nsimulator_config: {target_realtime_rate: 0.01}\n")  # 100 s of wall time
    p = subprocess.Popen(CLI + ["simulate", "--config", str(run), "--out", str(tmp_path / "r"), "--no-plots"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    time.sleep(6)
    p.send_signal(signal.SIGTERM)
    t0 = time.monotonic()
    _, err = p.communicate(timeout=60)
    assert p.returncode == 143 and time.monotonic() - t0 < 10, err
    assert "SIGTERM" in err and "Traceback" not in err


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_just_after_the_result_was_printed_gives_its_status_and_one_line(sig):
    """Before: CPython's teardown restored the default handlers, so such a signal gave -15/-2 and no line."""
    rng = random.Random(sig)
    seen = set()
    for _ in range(8):
        p = subprocess.Popen(CLI + ["info"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
        p.stdout.readline()  # the result is being printed
        time.sleep(rng.uniform(0.0, 0.3))
        try:
            p.send_signal(sig)
        except ProcessLookupError:
            pass
        out, err = p.communicate(timeout=60)
        assert p.returncode in (0, 128 + sig), (p.returncode, err)
        if p.returncode == 128 + sig:
            assert b"after the command had finished; its outputs are complete" in err and err.count(b"\n") == 1
        seen.add(p.returncode)
    assert seen <= {0, 128 + sig}


@pytest.mark.slow
def test_a_reader_that_leaves_early_gives_141_and_no_traceback():
    """A 600 kB --json into `head -c 10`: Python's buffered stdout dropped the rest silently (exit 0)."""
    cmd = " ".join(CLI) + " frf --direction x --num-frequencies 8000 --json | head -c 10 > /dev/null; " \
                          "echo ${PIPESTATUS[0]} >&2"
    r = subprocess.run(["bash", "-c", cmd], capture_output=True, text=True, timeout=300)
    assert r.stderr.strip().splitlines()[-1] == "141", r.stderr
    assert "Traceback" not in r.stderr and "BrokenPipe" not in r.stderr


@pytest.mark.slow
def test_stdout_is_written_completely_when_the_reader_stays():
    r = subprocess.run(CLI + ["frf", "--direction", "x", "--num-frequencies", "8000", "--json"], capture_output=True,
                       timeout=300)
    import json

    assert r.returncode == 0 and len(json.loads(r.stdout)["frequencies_hz"]) == 8000
