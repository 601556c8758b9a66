# Offline step-control search for the double-step strategy (paper IV-A, V): the controls
# c = (theta_s, theta_l) [rad] of the first step; the second brings the trailing foot next
# to the stepping foot (pushlab/control/trailing_step.py), or catches the body at the
# capture point when Phase 2 cannot stop it (pushlab/control/catch_step.py), and is not
# searched.
# `pushlab search-steps configs/search_steps_double.yaml --out policies/double-step.json`.
# The sample pushes of configs/search_steps.yaml, on 5 x 5 grids around the cells the
# single-step search found (forward 5 x 8: the arm swing's forward cells run from theta_l
# 0.3 at 30 kg m/s to -0.3 at 70), with pushes above the single step's samples where the
# catch takes over (-45, -90, -135 and 180 degrees); one refinement round at half the
# spacing follows.
strategy: double-step
variant: nominal
refine_rounds: 1
samples:
  - direction_deg: 0
    impulses_kgms: [30, 40, 50, 55, 60, 65, 70]
    theta_s_rad: [0.2, 0.6, 5]
    theta_l_rad: [-0.35, 0.35, 8]
  - direction_deg: -45
    impulses_kgms: [30, 40, 50, 55]
    theta_s_rad: [0.1, 0.5, 5]
    theta_l_rad: [-0.1, 0.3, 5]
  - direction_deg: -90
    impulses_kgms: [25, 35, 40, 44]
    theta_s_rad: [-0.2, 0.2, 5]
    theta_l_rad: [0.05, 0.45, 5]
  - direction_deg: -135
    impulses_kgms: [20, 30, 40]
    theta_s_rad: [-0.6, -0.2, 5]
    theta_l_rad: [-0.1, 0.3, 5]
  - direction_deg: 180
    impulses_kgms: [18, 25, 30, 35]
    theta_s_rad: [-0.8, -0.2, 5]
    theta_l_rad: [-0.1, 0.3, 5]
