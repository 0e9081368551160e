"""A batch of forked tasks ends quietly: its workers never inherit the command's signal handler."""

import signal

from antenna_drake.loop_analysis.runs import TaskBatch


def _square(x):
    return x * x


def test_workers_of_a_finished_batch_end_without_a_traceback(capfd):
    def raising(signum, frame):  # what the command's guard does on SIGTERM: raise KeyboardInterrupt
        raise KeyboardInterrupt(signal.Signals(signum).name)

    previous = signal.signal(signal.SIGTERM, raising)
    try:
        for _ in range(10):  # the workers wait for the next task when the batch ends: a race, tried often
            batch = TaskBatch({f"t{i}": (lambda i=i: _square(i)) for i in range(4)}, workers=2)
            assert batch.workers == 2
            assert batch.results() == {f"t{i}": i * i for i in range(4)}
    finally:
        signal.signal(signal.SIGTERM, previous)
    err = capfd.readouterr().err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
