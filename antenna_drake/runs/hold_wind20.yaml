# Regulation at home for 3 s against a steady 20 m/s wind (no gusts), the default cascade controller with
# task-space integral action. Requirement: final_boresight_error_deg (mean over the last 0.2 s) <= 0.005 deg.
#   antenna-drake simulate --config hold_wind20 --out run_hold --json
scenario: paper_calibrated
maneuver: hold
duration_s: 3.0
wind: {mean_speed_m_s: 20.0, turbulence_intensity: 0.0}
