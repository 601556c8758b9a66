"""Linear blends over a duration: the hip's kp regain over β1 (III-B), the swing leg's
regain over β2 and the return to upright over β3 (IV-B)."""

from __future__ import annotations


def ramp(time_s: float, start_s: float, duration_s: float) -> float:
    """The fraction of ``duration_s`` elapsed since ``start_s``, capped at 1."""
    return min(1.0, (time_s - start_s) / duration_s)
