# Verification map and iterative refinement of the double-step control table (paper V,
# Fig. 4): `pushlab refine configs/refine_double.yaml --out out/refine_double`.
# Every grid point [N] of the right half-plane inside the double step's domain
# Ω = H(double-step) − H(single-step) of `domains` is pushed with the current table; each
# 8-connected region of failures gets a new sample searched at its centroid push, in a
# (θs, θl) window of ± window_rad around the current c(v) with window_cells values per
# axis (then search_refine_rounds rounds at half spacing); then the map is verified again,
# up to `rounds` refinement rounds. The paper's grid: 50 N apart. At the end the max
# push in maxpush_directions_deg (above the lower strategy's, as `pushlab domains`
# measures it) is measured with the starting and the refined table (the spline is
# global, so a sample can lower another direction's max); [] skips the check.
strategy: double-step
table: policies/double-step.json
domains: policies/domains.json
variant: nominal
duration_s: 0.2
fx_n: {start: -500, stop: 500, step: 50}
fy_n: {start: -500, stop: 0, step: 50}
window_rad: [0.2, 0.2]
window_cells: [5, 5]
search_refine_rounds: 1
rounds: 2
maxpush_directions_deg: [0, -45, -90, -135, 180]
