# Rollouts of the shipped PPO policy (policies/ppo) under the pushes it was trained on: the
# right half-plane (-180 to 0 deg), 10-45 kg m/s. The policy acts through the learning
# environment, so frames carry its action (`action.env`) besides the torques, and the
# Minari export's actions are the environment's (action_mode "offset").
#   pushlab dataset build datasets/ppo-rollouts.yaml --out out/ppo-rollouts --format minari
name: ppo-rollouts
description: >-
  The shipped pushlab PPO policy (offsets of the stance PD targets at 50 Hz) under random
  0.2 s chest pushes from -180 to 0 deg, 10-45 kg m/s; 200 episodes.
task: Recover balance after a push to the chest
strategies: [ppo]
variants: [nominal]
pushes:
  - random:
      count: 200
      directions_deg: [-180, 0]
      impulses_kgms: [10, 45]
      seed: 0
duration_s: 0.2
settle_s: 5.0
seeds: [0]
fps: 50
fields: [state, reward, privileged]
