# Offline step-control search for the single-step strategy (paper IV-A, V):
# `pushlab search-steps configs/search_steps.yaml --out policies/single-step.json`.
# Per direction: the sample impulses [kg m/s] and the coarse grid over the controls
# c = (theta_s, theta_l) [rad] added to the swing hip's sagittal and lateral angles,
# each as [start, stop, count]; one refinement round at half the spacing follows.
# Directions cover the right half-plane (0 to 180 through -90); the left half is mirrored.
strategy: single-step
variant: nominal
refine_rounds: 1
samples:
  - direction_deg: 0
    impulses_kgms: [30, 40, 50, 55, 60, 65, 70]
    theta_s_rad: [0.0, 0.7, 8]
    theta_l_rad: [-0.4, 0.3, 8]
  - direction_deg: -45
    impulses_kgms: [30, 40]
    theta_s_rad: [-0.1, 0.5, 7]
    theta_l_rad: [-0.3, 0.4, 8]
  - direction_deg: -90
    impulses_kgms: [25, 35]
    theta_s_rad: [-0.3, 0.3, 7]
    theta_l_rad: [-0.6, 0.4, 6]
  - direction_deg: -135
    impulses_kgms: [20, 30]
    theta_s_rad: [-0.8, 0.0, 7]
    theta_l_rad: [-0.3, 0.4, 6]
  - direction_deg: 180
    impulses_kgms: [18, 25, 30]
    theta_s_rad: [-0.9, -0.1, 7]
    theta_l_rad: [0.0, 0.5, 6]
