# The paper's mechanism (Zhang et al. 2022) with leg stiffness K1 = 2e7 N/m, no load.
# Provenance: masses and inertia tensors are Table 1 (given); K1 is given;
# everything else (joint layout, home height, centre-of-mass offsets, stroke,
# limits, bushings) is assumed by antenna-drake (see docs/scenarios.md, "Assumed geometry").
name: paper_k1
description: "Paper mechanism, leg stiffness K1 = 2e7 N/m, no load (geometry assumed)"
layout:                              # assumed symmetric 6-6 layout
  base_radius_m: 1.00
  base_pair_center_deg: 0.0
  base_pair_separation_deg: 24.0
  platform_radius_m: 0.55
  platform_pair_center_deg: 60.0
  platform_pair_separation_deg: 24.0
  platform_joint_z_m: -0.12
home_height_m: 1.25                  # assumed
lower_link:                          # Table 1; com offset c_i1 assumed
  mass_kg: 3.3813
  inertia_kg_m2: [0.0657, 0.0646, 0.0028, 0.0, 0.0, 0.0]
  com_offset_m: 0.30
upper_link:                          # Table 1; com offset c_i2 assumed
  mass_kg: 2.3543
  inertia_kg_m2: [0.0394, 0.0394, 0.0014, 0.0, 0.0, 0.0]
  com_offset_m: 0.25
platform:                            # Table 1, platform and reflector
  mass_kg: 62.1669
  inertia_kg_m2: [17.0124, 10.2546, 10.2396, 0.0, 0.0, 0.0]
payload:
  mass_kg: 0.0
  inertia_kg_m2: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  com_m: [0.0, 0.0, 0.0]
legs:
  stiffness_n_per_m: 2.0e7           # K1, given
  damping_n_s_per_m: 0.0
  length_min_m: 1.00                 # assumed stroke
  length_max_m: 1.60
  force_limit_n: 60000.0             # assumed
actuator:                            # assumed 60 kN direct-drive ball-screw actuator (docs/closed_loop.md)
  rotor_inertia_kg_m2: 0.03          # rotor, brake and screw at the motor shaft
  gear_ratio: 1.0
  screw_lead_m: 0.02                 # reflected mass 0.03 (2 pi / 0.02)^2 = 2961 kg
  nut_mass_kg: 0.0                   # counted in the Table 1 link masses
  viscous_friction_n_s_per_m: 2000.0
  coulomb_friction_n: 300.0
  coulomb_smoothing_speed_m_s: 0.001
  speed_limit_m_s: 0.25
  drive_time_constant_s: 0.0005      # force (current) loop, first-order lag
leg_model: series_elastic            # closed-loop leg model (modal analysis locks the actuators)
bushing:                             # closes the loops at B_i (assumed)
  force_stiffness_n_per_m: 1.0e10
  force_damping_n_s_per_m: 2.0e4
limits:                              # assumed
  universal_angle_limit_deg: 45.0
  spherical_angle_limit_deg: 45.0
  max_jacobian_condition: 100.0
model:
  sdf_url: package://antenna_drake/antenna_6ups.sdf
gravity_m_s2: [0.0, 0.0, -9.81]
