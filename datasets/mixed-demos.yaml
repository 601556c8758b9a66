# Expert demonstrations: the mixed controller (in place, single, double or crossover step,
# picked per push from its measured domains) under random chest pushes in every direction,
# recovered and failed alike. The impulses span its envelope (README "Table I") and go
# beyond it; each episode is 5.4 s of simulation.
#   pushlab dataset build datasets/mixed-demos.yaml --out out/mixed-demos --format lerobot
name: mixed-demos
description: >-
  The pushlab mixed controller recovering (or not) from random 0.2 s chest pushes in every
  direction, 10-80 kg m/s, on the nominal humanoid; 200 episodes from the settled stance.
task: Recover balance after a push to the chest
strategies: [mixed]
variants: [nominal]
pushes:
  - random:
      count: 200
      directions_deg: [-180, 180]
      impulses_kgms: [10, 80]
      seed: 0
duration_s: 0.2
settle_s: 5.0
seeds: [0]
fps: 50
fields: [state, reward, privileged]
