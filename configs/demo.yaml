# `make demo` (pushlab demo): the mixed controller, the learned policy and the hip strategy
# in the paper's five directions, by a coarse max-push search (bisection to 5 kg m/s, robust
# check on a 10 kg m/s grid). Table-I-style table, success maps, domains and one recorded
# stepping recovery are written beside the campaign's own report (out/demo).
name: demo
strategies: [mixed, ppo, hip]
variants: [nominal]
pushes:
  - maxpush:
      directions_deg: [0, -45, -90, -135, 180]
      tol_kgms: 5.0
      grid_kgms: 10.0
      start_kgms: 20.0
      max_kgms: 160.0
duration_s: 0.2
settle_s: 5.0
seeds: [0]
logging: none
