# The paper's mechanism (K1) carrying the paper's 10 t load case.
# The paper gives only the mass (10 t). Assumed: a rigid load whose centre of
# mass is 0.5 m above the platform centre C, with the inertia of a uniform
# 1.5 m x 1.5 m x 1.0 m block: Ixx = Iyy = m (1.5^2 + 1.0^2) / 12, Izz = m (1.5^2 + 1.5^2) / 12.
name: paper_10t
description: "Paper mechanism, K1, 10 t load 0.5 m above the platform centre (load geometry assumed)"
base_scenario: paper_k1
payload:
  mass_kg: 10000.0
  inertia_kg_m2: [2708.3333333333, 2708.3333333333, 3750.0, 0.0, 0.0, 0.0]
  com_m: [0.0, 0.0, 0.5]
