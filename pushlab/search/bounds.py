"""The range of a push a user may ask for: what the model can meaningfully receive.

- duration: at least one physics step (``timestep_s`` of the variant; a shorter pulse
  would fall between two steps) and at most the judging time ``settle_s`` (a push still
  going on when the trial is judged is not a push to recover from);
- impulse ΔP: finite, >= 0 and at most IMPULSE_CEILING_FACTOR times the model's
  capturability limit, the largest instantaneous impulse that any number of steps can
  capture in the most favourable direction (:func:`pushlab.search.limits.lipm_bound`,
  ``steps=None``; ``pushlab limits --steps N`` prints it per direction): a push beyond it
  only measures the solver, not a balance strategy;
- force: the impulse over the duration, so at most the impulse ceiling / duration;
- judging time ``settle_s``: > 0 and at most MAX_SETTLE_S.

Each check returns the value or raises :class:`~pushlab.validate.InputError` naming the key,
the bound and what it means.
"""

from __future__ import annotations

from functools import lru_cache

from pushlab.model.params import variant_params
from pushlab.search.limits import lipm_bound
from pushlab.validate import fail, number

IMPULSE_CEILING_FACTOR = 3.0
"""The largest impulse accepted, in units of the model's N-step capturability limit."""
CEILING_DIRECTIONS_DEG = tuple(range(0, 360, 15))
"""Directions over which the capturability limit's maximum is taken."""
MAX_SETTLE_S = 60.0
"""The longest judging time [s]: twelve times the protocol's 5 s (docs/design.md)."""


def timestep_s(variant: str) -> float:
    """One physics step of a variant [s]."""
    return variant_params(variant).timestep_s


@lru_cache(maxsize=16)
def impulse_ceiling_kgms(variant: str) -> float:
    """IMPULSE_CEILING_FACTOR x the largest instantaneous impulse [kg m/s] that any number
    of steps can capture, over CEILING_DIRECTIONS_DEG (module docstring)."""
    return IMPULSE_CEILING_FACTOR * max(
        lipm_bound(d, variant=variant, steps=None)["instant_impulse_kgms"]
        for d in CEILING_DIRECTIONS_DEG)


def settle(key: str, value: object) -> float:
    """A judging time [s] in (0, MAX_SETTLE_S]."""
    return number(key, value, 0.0, strictly=True, maximum=MAX_SETTLE_S)


def duration(key: str, value: object, variant: str, settle_s: float) -> float:
    """A push duration [s] from one physics step to the judging time."""
    x = number(key, value)
    step = timestep_s(variant)
    if x < step:
        raise fail(key, f"must be >= {step:g} s (one physics step), got {value!r}")
    if x > settle_s:
        raise fail(key, f"must be <= {settle_s:g} s (the judging time), got {value!r}")
    return x


def impulse(key: str, value: object, variant: str) -> float:
    """An impulse [kg m/s] in [0, impulse_ceiling_kgms(variant)]."""
    x = number(key, value, 0.0)
    ceiling = impulse_ceiling_kgms(variant)
    if x > ceiling:
        raise fail(key, f"must be <= {ceiling:.0f} kg m/s ({IMPULSE_CEILING_FACTOR:g} x the "
                        f"model's capturability limit), got {value!r}")
    return x


def force(key: str, value: object, variant: str, duration_s: float) -> float:
    """A push force [N] whose impulse over ``duration_s`` is within :func:`impulse`'s bound."""
    x = number(key, value, 0.0)
    ceiling = impulse_ceiling_kgms(variant) / duration_s
    if x > ceiling:
        raise fail(key, f"must be <= {ceiling:.0f} N over {duration_s:g} s (an impulse of "
                        f"{IMPULSE_CEILING_FACTOR:g} x the model's capturability limit), got {value!r}")
    return x
