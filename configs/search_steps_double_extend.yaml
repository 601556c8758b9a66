# Samples added to the searched and refined double-step table (paper IV-A, V):
# `pushlab search-steps configs/search_steps_double_extend.yaml --extend
#  policies/double-step.json --out policies/double-step.json` (pushes the table already
# has are skipped).
#
# Backward, above the base config's last sample (35 kg m/s), the recovering cells are a
# scattered band of short steps, theta_s -0.55..-0.1 and theta_l -0.25..0.0 rad; without
# samples there the spline extrapolated from 30-35 kg m/s and every push from 38 fell.
# Run first with 40, 44, 48 and 52 (then `pushlab refine configs/refine_double.yaml`), and
# again with 46 and 50 added, where single trials still fell (README "Stepping").
# Sideways above the base config's 44 kg m/s (47, 50) and at -135 degrees above its 40
# (48) no cell of these grids recovers; the search reports them and leaves them out.
strategy: double-step
variant: nominal
refine_rounds: 1
samples:
  - direction_deg: 180
    impulses_kgms: [40, 44, 46, 48, 50, 52]
    theta_s_rad: [-0.5, -0.05, 7]
    theta_l_rad: [-0.3, 0.1, 6]
  - direction_deg: -135
    impulses_kgms: [48]
    theta_s_rad: [-0.6, -0.1, 6]
    theta_l_rad: [-0.2, 0.2, 5]
  - direction_deg: -90
    impulses_kgms: [47, 50]
    theta_s_rad: [-0.3, 0.3, 7]
    theta_l_rad: [-0.1, 0.4, 6]
