# PPO at a real budget (issue 32): 10 M control steps, the curriculum up to the mixed
# controller's sideways Table I push (70 kg m/s), checkpoints every 200 k steps:
#   nice pushlab rl train --config configs/ppo_10m.yaml --out out/ppo_10m
#   nice pushlab rl train --resume --out out/ppo_10m      # after an interruption
# Schema: pushlab/rl/config.py. Differences from configs/ppo.yaml: the budget, the
# curriculum's end, larger rollouts (2048 per env) with 5 epochs, and a wider evaluation.
seed: 0
total_timesteps: 10000000
n_envs: 2
vec_env: subproc
torch_threads: 1
checkpoint_freq_timesteps: 200000
env:
  variant: nominal
  direction_range_deg: [-180.0, 0.0]
  push_start_range_s: [0.2, 0.4]
  duration_s: 0.2
  settle_s: 3.0
  control_dt_s: 0.02
  action_scale_rad: 0.3
curriculum:
  impulse_min_kgms: 10.0
  impulse_max_start_kgms: 25.0
  impulse_max_end_kgms: 70.0
  ramp_fraction: 0.6
ppo:
  learning_rate: 3.0e-4
  n_steps: 2048
  batch_size: 1024
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
policy:
  net_arch: [256, 256]
  activation: tanh
  log_std_init: -1.5
normalize:
  norm_obs: true
  norm_reward: true
  clip_obs: 10.0
eval:
  freq_timesteps: 500000
  directions_deg: [0.0, -45.0, -90.0, -135.0, 180.0]
  impulses_kgms: [20.0, 30.0, 40.0, 50.0]
  settle_s: 5.0
