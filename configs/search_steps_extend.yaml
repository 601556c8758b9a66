# Samples added to the searched and refined single-step table (paper IV-A, V):
# `pushlab search-steps configs/search_steps_extend.yaml --extend policies/single-step.json
#  --out policies/single-step.json` (pushes the table already has are skipped).
#
# Sideways, above the hip strategy's max (40.6 kg m/s), the unloaded (left) leg must cross
# in front of the stance foot and land outside it. Its recovering cells form a narrow band,
# about 0.075 rad wide, near theta_s 0.2-0.3, theta_l -0.225..-0.15 rad, which the base
# config's 0.1 x 0.2 rad grid steps over; the grid here is 0.025 rad, then one refinement.
# From 38 kg m/s (the medial step of the base sample at 35 recovers to 36): with samples
# only at 38, 41 and 44 the spline overshot out of the band at 39-40 kg m/s.
# The thin-plate spline is global: these samples pull c(v) at -45 and -135 deg away from
# what recovered there (at -45 deg 55-60 kg m/s theta_l by 0.07-0.1 rad), so a sample
# each above the base config's there pins the surface (the base config's grids).
strategy: single-step
variant: nominal
refine_rounds: 1
samples:
  - direction_deg: -90
    impulses_kgms: [38, 40, 42, 44]
    theta_s_rad: [0.15, 0.3, 7]
    theta_l_rad: [-0.25, -0.1, 7]
  - direction_deg: -45
    impulses_kgms: [50]
    theta_s_rad: [-0.1, 0.5, 7]
    theta_l_rad: [-0.3, 0.4, 8]
  - direction_deg: -135
    impulses_kgms: [36]
    theta_s_rad: [-0.8, 0.0, 7]
    theta_l_rad: [-0.3, 0.4, 6]
  - direction_deg: 0
    impulses_kgms: [46, 48]
    theta_s_rad: [0.35, 0.55, 9]
    theta_l_rad: [-0.05, 0.15, 9]
