"""Learning: the gymnasium push-recovery environment (registered as
``pushlab/PushRecovery-v0``), PPO training and export, and the side-by-side comparison."""

import gymnasium as gym

gym.register(id="pushlab/PushRecovery-v0", entry_point="pushlab.rl.env:PushRecoveryEnv")
