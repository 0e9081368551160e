# hold_wind20 without the integral action (the P-only figure beside the requirement): the steady wind
# leaves a proportional offset.
#   antenna-drake simulate --config hold_wind20_p_only --out run_hold_p --json
scenario: paper_calibrated
maneuver: hold
duration_s: 3.0
wind: {mean_speed_m_s: 20.0, turbulence_intensity: 0.0}
controller: !CascadeControllerConfig
  integral_action: false
