"""The humanoid, built with ``mujoco.MjSpec`` from a parameter dataclass, and its names."""
