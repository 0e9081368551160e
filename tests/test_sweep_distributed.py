"""Sweeps on local worker processes and Dask under faults: lost workers, a lost scheduler, TLS, kills.

Every run is compared byte for byte with an uninterrupted in-process run of
the same sweep; processes are checked to be gone after their parent ends.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from sweep_helpers import DaskProcesses, SlowRoll, alive, children, env_with_tests, reference_csv

from antenna_drake import sweep as sw

SPEC = ["roll_deg=-20:20:41", "pitch_deg=-2:2:3"]  # 123 samples


# ----------------------------------------------------------------------
# Local worker processes
# ----------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("method", ["fork", "spawn"])
def test_local_workers_start_only_when_they_pay_and_give_the_in_process_result(tmp_path, scenario_k1,
                                                                               monkeypatch, method):
    monkeypatch.setenv("ANTENNA_DRAKE_SWEEP_START", method)
    monkeypatch.syspath_prepend(str(Path(__file__).parent))  # spawned workers import SlowRoll from here
    spec = sw.make_spec(SPEC)
    # slow samples (1.2 s in all with fork, 3.7 s with spawn): the remaining serial time exceeds twice the
    # start-up cost of the method (executors.STARTUP_COST_S); the delay does not enter the results
    metrics = [sw.KinematicsMetric(), SlowRoll(0.010 if method == "fork" else 0.030)]
    ref = reference_csv(scenario_k1, spec, tmp_path / "ref.csv", [sw.KinematicsMetric(), SlowRoll(0.0)], 4)
    res = sw.run_sweep(spec, scenario_k1, tmp_path / "two.csv", metrics=metrics, chunk_size=4, workers=2,
                       progress=False)
    assert res.worker_processes == 1 and res.output_path.read_bytes() == ref


@pytest.mark.parametrize("method", ["fork", "spawn"])
def test_a_worker_starts_only_when_the_remaining_serial_time_exceeds_twice_its_start_up(method):
    """The choice from the first chunk's measured cost (LocalProcesses._how_many), with given costs.

    (A real quick sweep's choice depends on the machine's load at the time: it is not asserted.)
    """
    from antenna_drake.sweep.chunks import ChunkResult
    from antenna_drake.sweep.executors import STARTUP_COST_S, LocalProcesses

    s = STARTUP_COST_S[method]
    ex = LocalProcesses(2, method=method)
    from types import SimpleNamespace

    rest = [SimpleNamespace(rows=np.zeros((4, 2)), names=("roll_deg", "pitch_deg"))
            for _ in range(19)]  # 76 pose samples after the first chunk of 4 (no scenario parameter)
    segments = [[None], list(rest)]
    for per_sample_s, expected in ((0.99 * 2 * s / 76, 0), (1.01 * 2 * s / 76, 1)):
        first = ChunkResult(0, "c0", "", {}, compute_time_s=4 * per_sample_s)
        assert ex._how_many(first, 4, rest, segments) == expected, ex.decision
        assert f"{expected} extra worker" in ex.decision


@pytest.mark.slow
def test_a_local_worker_that_dies_has_its_chunks_recomputed(tmp_path, scenario_k1, capsys, monkeypatch):
    from antenna_drake.sweep.executors import ACTIVE_PIDS

    monkeypatch.setenv("ANTENNA_DRAKE_SWEEP_START", "fork")
    spec = sw.make_spec(SPEC)
    metrics = [sw.KinematicsMetric(), SlowRoll(0.010)]
    ref = reference_csv(scenario_k1, spec, tmp_path / "ref.csv", [sw.KinematicsMetric(), SlowRoll(0.0)], 4)
    killed = []

    def kill_worker(r):
        if len(killed) == 0 and ACTIVE_PIDS and r.index > 2:
            pid = min(ACTIVE_PIDS)
            assert pid in children(os.getpid())
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)

    res = sw.run_sweep(spec, scenario_k1, tmp_path / "w.csv", metrics=metrics, chunk_size=4, workers=2,
                       progress=False, on_chunk_done=kill_worker)
    assert killed and res.output_path.read_bytes() == ref and res.num_samples == 123 and not ACTIVE_PIDS
    assert f"worker process {killed[0]} ended (killed by SIGKILL)" in capsys.readouterr().err


# ----------------------------------------------------------------------
# Dask: lost workers, lost scheduler
# ----------------------------------------------------------------------
@pytest.mark.slow
def test_dask_worker_and_scheduler_loss(tmp_path, scenario_k1):
    spec = sw.make_spec(SPEC)
    metrics = [sw.KinematicsMetric(), SlowRoll(0.004)]
    ref = reference_csv(scenario_k1, spec, tmp_path / "ref.csv", [sw.KinematicsMetric(), SlowRoll(0.0)], 3)
    cluster = DaskProcesses(tmp_path, n_workers=2)
    try:
        # 1. one of two workers killed mid-sweep: its tasks are retried on the other; identical result
        seen = []

        def kill_first(r):
            seen.append(r.index)
            if len(seen) == 5:
                cluster.workers[0].send_signal(signal.SIGKILL)

        res = sw.run_sweep(spec, scenario_k1, tmp_path / "d1.csv", metrics=metrics, chunk_size=3,
                           scheduler=cluster.address, progress=False, on_chunk_done=kill_first, timeout_s=5)
        assert cluster.workers[0].wait(timeout=10) == -signal.SIGKILL
        assert res.output_path.read_bytes() == ref and res.chunks_computed == 41

        # 2. the only worker killed mid-sweep (command line): exit 3 within the timeout, one line, chunks kept
        out = tmp_path / "d2.csv"
        cmd = [sys.executable, "-m", "antenna_drake.cli", "sweep", "--grid", "roll_deg=-20:20:41", "--grid",
               "pitch_deg=-20:20:41", "--metrics", "modal", "--chunk-size", "2", "--scheduler", cluster.address,
               "--timeout-s", "2", "--out", str(out), "--no-progress"]
        p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        t_end = time.monotonic() + 60
        while len(list(sw.parts_dir(out).glob("chunk-*.csv"))) < 5 and time.monotonic() < t_end:
            time.sleep(0.01)
        cluster.workers[1].send_signal(signal.SIGKILL)
        t_kill = time.monotonic()
        stdout, stderr = p.communicate(timeout=60)
        waited = time.monotonic() - t_kill
        assert p.returncode == 3 and stdout == "" and stderr.count("\n") == 1, stderr
        assert "no dask worker has been connected" in stderr and "--timeout-s" in stderr
        assert 2.0 < waited < 2.0 + 6.0  # the timeout plus polling and process exit
        kept = len(list(sw.parts_dir(out).glob("chunk-*.csv")))
        assert kept >= 5 and not out.exists()

        # 3. the scheduler killed mid-sweep: SweepFailed in bounded time, finished chunks kept and resumable
        cluster.workers.append(cluster.add_worker())
        cluster.wait_for_workers(1)

        seen.clear()

        def kill_scheduler(r):
            seen.append(r.index)
            if len(seen) == 5:
                cluster.scheduler.send_signal(signal.SIGKILL)

        t0 = time.monotonic()
        with pytest.raises(sw.SweepFailed, match="scheduler .* (was lost|has not answered)"):
            sw.run_sweep(spec, scenario_k1, tmp_path / "d3.csv", metrics=metrics, chunk_size=3,
                         scheduler=cluster.address, progress=False, on_chunk_done=kill_scheduler, timeout_s=2)
        assert time.monotonic() - t0 < 30
        res = sw.run_sweep(spec, scenario_k1, tmp_path / "d3.csv", metrics=metrics, chunk_size=3, progress=False)
        assert res.chunks_reused >= 5 and res.output_path.read_bytes() == ref
    finally:
        cluster.close()


@pytest.mark.parametrize("address, fragment", [
    ("not a url", "is not a scheduler address of the form tcp://HOST:PORT"),
    ("", "--scheduler is empty"),
    ("ucx://10.0.0.5:8786", "the scheme 'ucx' is not supported"),
    ("tcp://10.0.0.5:99999", "PORT in [1, 65535]"),
    ("tls://127.0.0.1:8786", "a tls:// scheduler needs a security file"),
])
def test_scheduler_addresses_are_checked_before_any_work(tmp_path, capsys, address, fragment):
    from antenna_drake.cli import main

    out = tmp_path / "s.csv"
    assert main(["sweep", "--grid", "roll_deg=0:1:2", "--scheduler", address, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert fragment in err and err.count("\n") == 1 and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


# ----------------------------------------------------------------------
# TLS
# ----------------------------------------------------------------------
def _certificates(folder: Path) -> dict:
    """A CA and one certificate for 127.0.0.1 signed by it (openssl command line)."""
    def ssl(*args):
        subprocess.run(["openssl", *args], check=True, capture_output=True, cwd=folder, timeout=60)

    ec = ["-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes"]
    ssl("req", "-x509", *ec, "-keyout", "ca.key", "-out", "ca.pem", "-days", "2", "-subj", "/CN=antenna-drake-test-ca")
    ssl("req", *ec, "-keyout", "node.key", "-out", "node.csr", "-subj", "/CN=127.0.0.1")
    (folder / "ext.cnf").write_text("subjectAltName=IP:127.0.0.1\nextendedKeyUsage=serverAuth,clientAuth\n")
    ssl("x509", "-req", "-in", "node.csr", "-CA", "ca.pem", "-CAkey", "ca.key", "-CAcreateserial", "-out",
        "node.pem", "-days", "2", "-extfile", "ext.cnf")
    return {k: str(folder / v) for k, v in (("ca", "ca.pem"), ("cert", "node.pem"), ("key", "node.key"))}


@pytest.mark.slow
def test_a_tls_scheduler_with_generated_certificates(tmp_path, scenario_k1, capsys):
    from distributed import LocalCluster
    from distributed.security import Security

    from antenna_drake.cli import main

    c = _certificates(tmp_path)
    sec_file = tmp_path / "security.yaml"
    sec_file.write_text(f"tls_ca_file: {c['ca']}\ntls_client_cert: {c['cert']}\ntls_client_key: {c['key']}\n"
                        "require_encryption: true\n")
    sec = Security(tls_ca_file=c["ca"], tls_scheduler_cert=c["cert"], tls_scheduler_key=c["key"],
                   tls_worker_cert=c["cert"], tls_worker_key=c["key"], tls_client_cert=c["cert"],
                   tls_client_key=c["key"], require_encryption=True)
    spec = sw.make_spec(["roll_deg=-20:20:21"])
    ref = reference_csv(scenario_k1, spec, tmp_path / "ref.csv", ["static_forces"], 4)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, protocol="tls://", host="127.0.0.1",
                      security=sec, dashboard_address=None) as cluster:
        addr = cluster.scheduler_address
        assert addr.startswith("tls://127.0.0.1:")
        res = sw.run_sweep(spec, scenario_k1, tmp_path / "tls.csv", metrics=["static_forces"], chunk_size=4,
                           scheduler=addr, security=str(sec_file), progress=False)
        assert res.output_path.read_bytes() == ref and res.scheduler == addr
        out = tmp_path / "cli.csv"
        base = ["sweep", "--grid", "roll_deg=-20:20:21", "--metrics", "static_forces", "--chunk-size", "4",
                "--out", str(out), "--scheduler", addr, "--no-progress"]
        assert main(base + ["--security", str(sec_file), "--json"]) == 0
        assert json.loads(capsys.readouterr().out)["num_samples"] == 21 and out.read_bytes() == ref
        out.unlink()
        bad_key = tmp_path / "bad.yaml"
        bad_key.write_text(f"tls_ca_fille: {c['ca']}\n")
        missing = tmp_path / "missing.yaml"
        missing.write_text(f"tls_ca_file: {c['ca']}\ntls_client_cert: {tmp_path / 'nope.pem'}\n")
        for extra, fragment in (([], "a tls:// scheduler needs a security file"),
                                (["--security", str(bad_key)], "unknown key 'tls_ca_fille'; did you mean 'tls_ca_file'?"),
                                (["--security", str(missing)], f"tls_client_cert: no such file {tmp_path / 'nope.pem'}"),
                                (["--security", str(tmp_path / "none.yaml")], "no such file")):
            assert main(base + extra) == 2
            err = capsys.readouterr().err
            assert fragment in err and err.count("\n") == 1, err
        # a plain tcp client cannot talk to it, and --security does not apply to a tcp:// address
        assert main([*base[:-3], "--scheduler", addr.replace("tls://", "tcp://"), "--timeout-s", "3"]) == 2
        assert "cannot reach the dask scheduler" in capsys.readouterr().err
        assert main([*base[:-3], "--scheduler", addr.replace("tls://", "tcp://"), "--security", str(sec_file)]) == 2
        assert "applies to tls:// schedulers" in capsys.readouterr().err
    assert not out.exists()


# ----------------------------------------------------------------------
# Fault injection: kill `sweep` at seeded random moments, rerun, compare byte for byte
# ----------------------------------------------------------------------
def _kill_and_rerun(cmd, out: Path, ref: bytes, t_kill: float, sig: int) -> dict:
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env_with_tests())
    t0 = time.monotonic()
    kids: set[int] = set()
    while time.monotonic() - t0 < t_kill and p.poll() is None:
        kids.update(children(p.pid))
        time.sleep(0.01)
    kids.update(children(p.pid))
    if p.poll() is None:
        p.send_signal(sig)
    stdout, stderr = p.communicate(timeout=60)
    assert "Traceback" not in stderr, stderr
    if sig == signal.SIGKILL:
        assert p.returncode in (-signal.SIGKILL, 0)
    elif p.returncode not in (0, -sig):  # -sig: the signal came before the command installed its handler
        assert p.returncode == 128 + sig, (p.returncode, stderr)
        assert stderr.count("\n") == 1 and stderr.startswith("antenna-drake sweep: interrupted"), stderr
    assert alive(kids) == [], "a worker process outlived its parent"
    rerun = subprocess.run(cmd + (["--force"] if out.exists() else []), capture_output=True, text=True,
                           timeout=120, env=env_with_tests())
    assert rerun.returncode == 0, rerun.stderr
    assert out.read_bytes() == ref
    assert not sw.parts_dir(out).exists() and not list(out.parent.glob(f".{out.name}*"))
    out.unlink()
    return {"returncode": p.returncode, "t_kill": t_kill}


@pytest.mark.slow
def test_killing_sweep_at_random_moments_then_rerunning_gives_the_uninterrupted_result(tmp_path, scenario_k1):
    rng = np.random.default_rng(20261216)
    grid = ["--grid", "roll_deg=-20:20:21", "--grid", "pitch_deg=-20:20:21"]  # 441 samples, modal
    ref = reference_csv(scenario_k1, sw.make_spec([g for g in grid if g != "--grid"]), tmp_path / "ref.csv",
                        ["modal"], 8)
    out = tmp_path / "k.csv"
    base = [sys.executable, "-m", "antenna_drake.cli", "sweep", *grid, "--metrics", "modal",
            "--chunk-size", "8", "--out", str(out), "--no-progress"]
    t0 = time.monotonic()
    r = subprocess.run(base + ["--workers", "2", "--json"], capture_output=True, text=True, timeout=120)
    t_run = time.monotonic() - t0
    assert r.returncode == 0 and json.loads(r.stdout)["worker_processes"] == 1 and out.read_bytes() == ref
    out.unlink()
    seen = []
    for sig in (signal.SIGKILL, signal.SIGTERM, signal.SIGINT):
        seen.append(_kill_and_rerun(base + ["--workers", "2"], out, ref, float(rng.uniform(0.05, t_run)), sig))
    cluster = DaskProcesses(tmp_path, n_workers=1)
    try:
        for sig in (signal.SIGKILL, signal.SIGTERM):
            seen.append(_kill_and_rerun(base + ["--scheduler", cluster.address], out, ref,
                                        float(rng.uniform(0.05, t_run)), sig))
    finally:
        cluster.close()
    assert any(s["returncode"] != 0 for s in seen)  # the kills did land mid-run
