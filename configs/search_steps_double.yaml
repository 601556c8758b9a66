# Offline step-control search for the double-step strategy (paper IV): the controls of
# the first step; the second brings the trailing foot next to the stepping foot.
# `pushlab search-steps configs/search_steps_double.yaml --out policies/double-step.json`.
# The grids are centred on where the single-step search found its cells.
strategy: double-step
variant: nominal
refine_rounds: 1
samples:
  - direction_deg: 0
    impulses_kgms: [35, 50]
    theta_s_rad: [0.2, 0.6, 5]
    theta_l_rad: [0.1, 0.5, 5]
  - direction_deg: -45
    impulses_kgms: [35]
    theta_s_rad: [0.0, 0.4, 5]
    theta_l_rad: [0.0, 0.4, 5]
  - direction_deg: -135
    impulses_kgms: [22]
    theta_s_rad: [-0.4, 0.0, 5]
    theta_l_rad: [0.1, 0.5, 5]
  - direction_deg: 180
    impulses_kgms: [20]
    theta_s_rad: [-0.4, 0.0, 5]
    theta_l_rad: [0.0, 0.4, 5]
