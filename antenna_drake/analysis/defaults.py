"""Defaults of the harmonic analysis, declared once (the command line, the sweep and the analysis import them).

They are the paper's settings of its harmonic-response study (Zhang et al.
2022, Sec. 4.2: 500 N along x, y and z at the platform centre, structural
damping ratio 0.02; its Table 4 frequencies lie on a logarithmic grid of 50
points per decade), used as the defaults of every mechanism so
that a plain ``antenna-drake frf`` compares with the paper.
:mod:`antenna_drake.paper.values` refers to these names; nothing else writes
the numbers.

Examples
--------
>>> from antenna_drake.analysis.defaults import HARMONIC_FORCE_N, MODAL_DAMPING_RATIO, GRID_POINTS_PER_DECADE
>>> HARMONIC_FORCE_N, MODAL_DAMPING_RATIO, GRID_POINTS_PER_DECADE
(500.0, 0.02, 50)
"""

#: Amplitude of the harmonic force at the platform centre, N.
HARMONIC_FORCE_N = 500.0
#: Modal (structural) damping ratio applied to every mode, 1.
MODAL_DAMPING_RATIO = 0.02
#: Points per decade of the logarithmic comparison grid (the paper's load steps), 1.
GRID_POINTS_PER_DECADE = 50
