"""A batch of forked tasks ends quietly: its workers never inherit the command's signal handler.

Run in a fresh single-threaded interpreter: a batch forks only there (with threads it runs in-process).
"""

import subprocess
import sys

SCRIPT = r"""
import signal
from antenna_drake.loop_analysis.runs import TaskBatch

def raising(signum, frame):  # what the command's guard does on SIGTERM: raise KeyboardInterrupt
    raise KeyboardInterrupt(signal.Signals(signum).name)

def square(i):
    return i * i

signal.signal(signal.SIGTERM, raising)
for _ in range(10):  # the workers wait for the next task when the batch ends: a race, tried often
    batch = TaskBatch({f"t{i}": (lambda i=i: square(i)) for i in range(4)}, workers=2)
    assert batch.workers == 2, batch.workers
    assert batch.results() == {f"t{i}": i * i for i in range(4)}
print("ok")
"""


def test_workers_of_a_finished_batch_end_without_a_traceback():
    r = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, timeout=120,
                       env={"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "PATH": "/usr/bin:/bin"})
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stderr
    assert "Traceback" not in r.stderr and "KeyboardInterrupt" not in r.stderr, r.stderr
