"""Checked reading of user configs (campaigns, searches, recipes): each helper returns the
value or raises :class:`InputError` naming the key and the value, in one line, e.g.
``pushes[0].impulses_kgms[1]: must be >= 0, got -5``."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml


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


def number(key: str, value: Any, minimum: float | None = None, strictly: bool = False,
           maximum: float | None = None) -> float:
    """A finite number >= ``minimum`` (> with ``strictly``) and <= ``maximum``."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise fail(key, f"must be a finite number, got {value!r}")
    if minimum is not None and (value < minimum or (strictly and value == minimum)):
        raise fail(key, f"must be {'>' if strictly else '>='} {minimum:g}, got {value!r}")
    if maximum is not None and value > maximum:
        raise fail(key, f"must be <= {maximum:g}, got {value!r}")
    return float(value)


def integer(key: str, value: Any, minimum: int | None = None, maximum: int | None = None) -> int:
    """An integer (not a bool) in [``minimum``, ``maximum``]."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise fail(key, f"must be an integer, got {value!r}")
    if minimum is not None and value < minimum:
        raise fail(key, f"must be >= {minimum}, got {value!r}")
    if maximum is not None and value > maximum:
        raise fail(key, f"must be <= {maximum}, got {value!r}")
    return value


def normalised_deg(angle_deg: float) -> float:
    """A finite angle [deg] in (-180, 180]; an angle already there is returned as given, a
    wrapped one rounded to 1e-9 deg (as :func:`pushlab.sim.push.polar_force` rounds), so the
    same direction gives the same trial id however it was written."""
    wrapped = math.remainder(angle_deg, 360.0)
    if wrapped != angle_deg:
        wrapped = round(wrapped, 9) + 0.0
    return 180.0 if wrapped == -180.0 else wrapped


def angle(key: str, value: Any) -> float:
    """A direction [deg]: any finite angle, normalised to (-180, 180]."""
    return normalised_deg(number(key, value))


def angles(key: str, value: Any) -> list[float]:
    return [angle(f"{key}[{i}]", v) for i, v in enumerate(nonempty_list(key, value))]


def nonempty_list(key: str, value: Any) -> list:
    if not isinstance(value, list) or not value:
        raise fail(key, f"must be a non-empty list, got {value!r}")
    return value


def numbers(key: str, value: Any, minimum: float | None = None,
            maximum: float | None = None) -> list[float]:
    return [number(f"{key}[{i}]", v, minimum, maximum=maximum)
            for i, v in enumerate(nonempty_list(key, value))]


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


AXIS_MAX_POINTS = 100_000
"""The most values one axis may have (a grid of trials beyond it would run for weeks)."""


def parse_axis(key: str, value: Any) -> Axis:
    """A ``{start, stop, step}`` mapping as an Axis of at most AXIS_MAX_POINTS values;
    errors name ``key`` and the value."""
    raw = mapping(key, value, ["start", "stop", "step"], ["start", "stop", "step"])
    axis = Axis(number(f"{key}.start", raw["start"]), number(f"{key}.stop", raw["stop"]),
                number(f"{key}.step", raw["step"], 0.0, strictly=True))
    if axis.stop < axis.start:
        raise fail(f"{key}.stop", f"must be >= start ({axis.start:g}), got {raw['stop']!r}")
    span = (axis.stop - axis.start) / axis.step
    if not span + 1 <= AXIS_MAX_POINTS:  # also an overflow to inf
        raise fail(f"{key}.step", f"gives more than {AXIS_MAX_POINTS} values, got {raw['step']!r}")
    return axis


def grid_count(key: str, value: Any, minimum: int = 2, maximum: int = 101) -> int:
    """The number of values of a grid axis, an integer in [minimum, maximum]."""
    return integer(key, value, minimum, maximum)


_FLOAT_TAG = "tag:yaml.org,2002:float"
_FLOAT = re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                    |[-+]?[0-9][0-9_]*[eE][-+]?[0-9]+
                    |[-+]?\.[0-9][0-9_]*(?:[eE][-+]?[0-9]+)?
                    |[-+]?\.(?:inf|Inf|INF)
                    |\.(?:nan|NaN|NAN))$""", re.X)


class ConfigLoader(yaml.SafeLoader):
    """PyYAML's safe loader with YAML 1.2's floats: ``1e-6`` and ``1.0e6`` are numbers (YAML
    1.1, PyYAML's default, reads a float without a dot or an exponent sign as text)."""


ConfigLoader.yaml_implicit_resolvers = {
    first: [(tag, rx) for tag, rx in resolvers if tag != _FLOAT_TAG]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()}
ConfigLoader.add_implicit_resolver(_FLOAT_TAG, _FLOAT, list("-+0123456789."))


def parse_yaml(text: str, where: str) -> Any:
    """A YAML document read with :class:`ConfigLoader`; InputError naming ``where`` and the
    line of a syntax error."""
    try:
        return yaml.load(text, Loader=ConfigLoader)  # ConfigLoader is a SafeLoader
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        at = f" at line {mark.line + 1}" if mark is not None else ""
        raise InputError(f"{where} is not valid YAML{at}") from None


def load_yaml(path: str | Path, what: str = "config") -> Any:
    """The parsed YAML of a config file; InputError (one line naming the file) when it cannot
    be read, is not UTF-8 text or is not YAML."""
    path = Path(path)
    where = f"{what} {str(path)!r}"
    try:
        data = path.read_bytes()
    except OSError as e:
        raise InputError(f"cannot read {where}: {e.strerror or e}") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise InputError(f"{where} is not UTF-8 text (byte {data[e.start]:#04x} at offset "
                         f"{e.start})") from None
    return parse_yaml(text, where)
