# `make demo`: the in-place strategies in the paper's five directions (Table I), on a coarse
# impulse grid, about a minute on 2 cores. Failed trials are recorded to out/demo/logs
# (MCAP for Foxglove, .rrd for `pushlab view`).
name: demo
strategies: [stance, ankle, hip]
variants: [nominal]
pushes:
  - directions_deg: [0, -45, -90, -135, 180]
    impulses_kgms: [10, 20, 30]
duration_s: 0.2
settle_s: 5.0
seeds: [0]
logging: failures
