# Uncertainty of the assumed quantities of the paper scenarios (paper_k1, paper_k2, paper_10t, paper_calibrated).
# Read by `antenna-drake predict` and `antenna-drake reproduce` (antenna_drake.config.uncertainty).
# The paper gives no geometry: every range below is an assumption of antenna-drake, stated with its reason.
# The calibrated payload of paper_calibrated is not listed: its uncertainty is the fit's covariance
# (paper_calibrated.covariance.yaml, 0.5 % frequency uncertainty), refitted when the geometry moves.
description: "assumed geometry of the 1.8 m antenna mount and the unstated settings of the paper's Table 2 study"
frequency_uncertainty_rel: 0.005
calibration_covariance: ""
refit_calibration: true
quantities:
  - parameter: base_radius_m
    distribution: uniform
    lower: 0.95
    upper: 1.05
    source: "assumed 1.00 m (chosen so the legs lean about 30 deg from vertical, which Table 3's heave/lateral ratio needs); +-5 %"
  - parameter: platform_radius_m
    distribution: uniform
    lower: 0.50
    upper: 0.60
    source: "assumed 0.55 m for a 1.8 m dish; +-0.05 m"
  - parameter: base_pair_separation_deg
    distribution: uniform
    lower: 20.0
    upper: 28.0
    source: "assumed 24 deg; +-4 deg (joint housings of a 60 kN actuator)"
  - parameter: platform_pair_separation_deg
    distribution: uniform
    lower: 20.0
    upper: 28.0
    source: "assumed 24 deg; +-4 deg"
  - parameter: platform_joint_z_m
    distribution: uniform
    lower: -0.17
    upper: -0.07
    source: "assumed 0.12 m below the platform centre C; +-0.05 m"
  - parameter: home_height_m
    distribution: uniform
    lower: 1.20
    upper: 1.30
    source: "assumed 1.25 m; +-0.05 m (stroke 1.0-1.6 m must still cover +-20 deg)"
  - parameter: lower_link_com_offset_m
    distribution: uniform
    lower: 0.20
    upper: 0.40
    source: "assumed c_i1 = 0.30 m from A_i (Table 1 gives the mass, not the position); +-0.1 m"
  - parameter: upper_link_com_offset_m
    distribution: uniform
    lower: 0.15
    upper: 0.35
    source: "assumed c_i2 = 0.25 m from B_i; +-0.1 m"
  - parameter: swing_period_s
    distribution: uniform
    lower: 4.0
    upper: 12.0
    source: "Table 2 study: the paper states no swing period; 8 s assumed (ship roll), 4-12 s"
  - parameter: added_load_com_z_m
    distribution: uniform
    lower: 0.0
    upper: 0.2
    source: "Table 2 study, hypothesis H2: the 10 t sit near the platform centre C, centre of mass 0-0.2 m above it"
  - parameter: payload_com_z_m
    distribution: uniform
    lower: 0.0
    upper: 0.25
    source: "prior of the calibrated payload's centre-of-mass height (Table 3 does not identify it): between C and 0.25 m above; used only by the conditional refit"
  # The controller's model error (control study only; antenna_drake.config.model_error): the ranges of the
  # requirement runs' model-error set, both signs where a sign is unknown.
  - parameter: model_error_payload_mass
    distribution: uniform
    lower: -0.2
    upper: 0.2
    source: "assumed: payload mass and inertia known to +-20 % (the requirement runs fly a model 20 % heavy)"
  - parameter: model_error_leg_stiffness
    distribution: uniform
    lower: -0.1
    upper: 0.1
    source: "assumed: leg stiffness known to +-10 % (joints, bearings and structure in series with the screw)"
  - parameter: model_error_joint_position_m
    distribution: uniform
    lower: 0.0
    upper: 5.0e-5
    source: "assumed: joint centres measured to 50 um (a survey of the assembled mount), directions of seed 0"
  - parameter: model_error_reflected_mass
    distribution: uniform
    lower: -0.2
    upper: 0.2
    source: "assumed: rotor and screw inertia known to +-20 % (catalogue values)"
  - parameter: model_error_friction
    distribution: uniform
    lower: -0.5
    upper: 0.5
    source: "assumed: drive friction known to +-50 % (it changes with temperature, load and wear)"
  - parameter: model_error_encoder_scale
    distribution: uniform
    lower: -1.0e-4
    upper: 1.0e-4
    source: "assumed: screw lead error 1e-4 (ball screw accuracy class of about 10 um per 100 mm)"
  - parameter: model_error_load_cell_scale
    distribution: uniform
    lower: -0.005
    upper: 0.005
    source: "assumed: load-cell calibration to +-0.5 %"
  - parameter: model_error_leg_temperature_difference_k
    distribution: uniform
    lower: 0.0
    upper: 5.0
    source: "assumed: up to 5 K between sunlit and shaded legs (steel legs, 1.2e-5 1/K)"
