"""Closed-loop analysis, above the control layer: the sampled loop's linear model (margins, poles,
sensitivity, disturbance response), exported linear models, the pointing error budget and the
operating envelope, and the batch runner of closed-loop simulations they share.

Modules: :mod:`~antenna_drake.loop_analysis.linearization` (Drake ``Linearize`` of the plant and
drives), :mod:`~antenna_drake.loop_analysis.loop` (``antenna-drake loop``),
:mod:`~antenna_drake.loop_analysis.linear_model` (``antenna-drake linearize``),
:mod:`~antenna_drake.loop_analysis.loop_response`, :mod:`~antenna_drake.loop_analysis.pointing_budget`,
:mod:`~antenna_drake.loop_analysis.envelope`, :mod:`~antenna_drake.loop_analysis.runs`.
"""
