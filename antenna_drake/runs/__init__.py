"""Shipped run files for ``antenna-drake simulate --config NAME`` (see :mod:`antenna_drake.config.run`).

Each reproduces one requirement of the closed loop exactly as the tests run it
(``tests/test_simulate.py``); ``--config NAME`` finds them by name, ``--config PATH`` takes any file.
"""
