# The paper's mechanism with leg stiffness K2 = 3e7 N/m (given); everything else as paper_k1.
name: paper_k2
description: "Paper mechanism, leg stiffness K2 = 3e7 N/m, no load (geometry assumed)"
base_scenario: paper_k1
legs:
  stiffness_n_per_m: 3.0e7
