"""Checked reading of user configs (campaigns, searches, recipes): each helper returns the
value or raises :class:`InputError` naming the key and the value, in one line, e.g.
``pushes[0].impulses_kgms[1]: must be >= 0, got -5``."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any


class InputError(ValueError):
    """Bad user input; the message is one line naming the key and the value."""


@dataclass(frozen=True)
class Axis:
    """An inclusive range ``start, start + step, ... <= stop``."""

    start: float
    stop: float
    step: float

    def values(self) -> list[float]:
        n = math.floor((self.stop - self.start) / self.step + 1e-9) + 1
        return [round(self.start + k * self.step, 9) for k in range(n)]


def fail(key: str, message: str) -> InputError:
    return InputError(f"{key}: {message}")


def mapping(key: str, value: Any, allowed: list[str], required: list[str]) -> dict:
    if not isinstance(value, dict):
        raise fail(key, f"must be a mapping, got {value!r}")
    for k in value:
        if k not in allowed:
            where = f"unknown key {k!r}" if key == "config" else f"unknown key {key}.{k}"
            raise InputError(f"{where} (known: {', '.join(allowed)})")
    for k in required:
        if k not in value:
            raise fail(key, f"missing key {k!r}")
    return value


def number(key: str, value: Any, minimum: float | None = None, strictly: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise fail(key, f"must be a finite number, got {value!r}")
    if minimum is not None and (value < minimum or (strictly and value == minimum)):
        raise fail(key, f"must be {'>' if strictly else '>='} {minimum:g}, got {value!r}")
    return float(value)


def nonempty_list(key: str, value: Any) -> list:
    if not isinstance(value, list) or not value:
        raise fail(key, f"must be a non-empty list, got {value!r}")
    return value


def numbers(key: str, value: Any, minimum: float | None = None) -> list[float]:
    return [number(f"{key}[{i}]", v, minimum) for i, v in enumerate(nonempty_list(key, value))]


def names(key: str, value: Any, known: dict) -> list[str]:
    names = nonempty_list(key, value)
    for i, name in enumerate(names):
        if name not in known:
            raise fail(f"{key}[{i}]", f"unknown name {name!r} (known: {', '.join(known)})")
    return list(names)


def choice(key: str, value: Any, known: tuple[str, ...]) -> str:
    if value not in known:
        raise fail(key, f"must be one of {', '.join(known)}, got {value!r}")
    return value


def parse_axis(key: str, value: Any) -> Axis:
    """A ``{start, stop, step}`` mapping as an Axis; errors name ``key`` and the value."""
    raw = mapping(key, value, ["start", "stop", "step"], ["start", "stop", "step"])
    axis = Axis(number(f"{key}.start", raw["start"]), number(f"{key}.stop", raw["stop"]),
                number(f"{key}.step", raw["step"], 0.0, strictly=True))
    if axis.stop < axis.start:
        raise fail(f"{key}.stop", f"must be >= start ({axis.start:g}), got {raw['stop']!r}")
    return axis
