# Robustness (paper VI) of the crossover step, which has no control table to run on the
# changed models (`pushlab robustness` covers the single step's table): sideways pushes
# across its band on limb mass -5 % / -10 % and shank length +6 %:
# `pushlab campaign configs/robustness_crossover.yaml --out out/robustness_crossover`
# (36 trials).
name: robustness-crossover
strategies: [crossover]
variants: [nominal, limb-mass-95, limb-mass-90, shank-106]
pushes:
  - directions_deg: [-90]
    impulses_kgms: [40, 44, 48, 52, 56, 60, 64, 68, 70]
duration_s: 0.2
settle_s: 5.0
seeds: [0]
logging: none
