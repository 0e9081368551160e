# The paper maneuver (roll 5, pitch 10, yaw 10 deg in 2 s, assumed profile) on the 10 t load case (paper_10t) in a
# gusty 20 m/s wind, the controller's model of platform and payload 20 % heavy (model error), sensor noise on.
# Requirement: max_boresight_error_deg <= pointing_requirement_deg (the paper's 0.05 deg; with --frequency-ghz F
# a tenth of the dish's beamwidth), judged at the beam; meets_requirement in the JSON.
#   antenna-drake simulate --config requirement_paper_10t --out run_10t --json
scenario: paper_10t
maneuver: paper
model_scale: 1.2
wind: {mean_speed_m_s: 20.0, turbulence_intensity: 0.15, seed: 3}
sensors: {noise: true, seed: 0}
