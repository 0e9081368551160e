# The paper maneuver (roll 5, pitch 10, yaw 10 deg in 2 s, assumed profile) on the 10 t load case (paper_10t) in a
# gusty 20 m/s wind, sensor noise on, and a controller told the mount wrong (model error): platform and payload
# 20 % heavy, legs 10 % softer than the plant's, every joint centre 50 um off (seeded directions). The other
# terms (thermal expansion, sensor scales, friction, reflected mass) are propagated by predict --study control.
# Requirement: the boresight error (angle between commanded and actual dish axis) <= 0.05 deg, the paper's bound
# (pointing_requirement_deg; with --frequency-ghz F a tenth of the dish's beamwidth); meets_requirement in the JSON.
#   antenna-drake simulate --config requirement_paper_10t --out run_10t --json
scenario: paper_10t
maneuver: paper
model_error:
  payload_mass: 0.2
  leg_stiffness: -0.1
  joint_position_m: 5.0e-5
  joint_position_seed: 1
wind: {mean_speed_m_s: 20.0, turbulence_intensity: 0.15, seed: 3}
sensors: {noise: true, seed: 0}
