# Samples added to the searched and refined double-step table (paper IV-A, V):
# `pushlab search-steps configs/search_steps_double_extend.yaml --extend
#  policies/double-step.json --out policies/double-step.json` (pushes the table already
# has are skipped).
#
# Backward, above the base config's last sample (35 kg m/s), the recovering cells are a
# scattered band of short steps, theta_s -0.4..-0.1 and theta_l -0.2..0.0 rad; without
# samples there the spline extrapolates from 30-35 kg m/s and every push from 38 falls.
# Sideways, samples above the base config's 44 kg m/s; at -135 degrees one above its 40
# pins the surface between the new backward samples and the sideways ones.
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
