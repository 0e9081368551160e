# A scenario for your own mount: start from a shipped scenario and give only what differs.
# Every section and field, with its unit: docs/scenarios.md. Use it with --scenario docs/my_mount.yaml
# (or a copy of it); --set KEY=VALUE changes one field on the command line.
base_scenario: paper_calibrated        # the paper's mechanism with its fitted modal payload
name: my_mount
description: "My mount: the paper's geometry, stiffer legs, a 3 t payload"
legs:
  stiffness_n_per_m: 2.5e7             # axial stiffness of one leg, N/m
  force_limit_n: 60000.0               # actuator force limit, N
payload:
  mass_kg: 3000.0                      # what the platform carries, kg (its inertia: the base scenario's)
  com_m: [0.0, 0.0, 0.2]               # its centre of mass in the platform frame P (origin at C), m
