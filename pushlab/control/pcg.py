"""Pose control graphs (paper IV-A, Fig. 1): finite-state machines of desired poses.

A PCG is data: each state names a pose (joint targets) and the condition that ends it,
either time-based (``time_s``) or sensor-based (``swing_contact``: the swing foot touches
the ground; ``com_speed_below_mps``: the CoM has slowed down). A state marked ``mirror``
hands the roles over when it ends: its ``next`` state is taken with the legs swapped
(the swing leg becomes the stance leg), so a cyclic graph of one swing walks (IV-A: "P_2
will transition to P_3 (the symmetric counterpart of P_1) after the swing foot contacts
the ground"). Poses are written for the
roles ``swing_*`` / ``stance_*`` (e.g. ``swing_hip_flex``) and bound to the left or right
leg when the stepping leg is chosen; other joints keep the quiescent stance targets.
Graphs live in ``configs/pcg/*.yaml``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

from pushlab.model import names as N
from pushlab.validate import load_yaml

ROLE_PREFIXES = ("swing_", "stance_")
CONDITIONS = ("time_s", "swing_contact", "com_speed_below_mps")


@dataclass(frozen=True)
class PcgState:
    """One pose of the graph and the condition that moves on to ``next`` (None: the end)."""

    name: str
    pose: dict[str, float]
    until: dict[str, float | bool]
    next: str | None = None
    mirror: bool = False
    """Leaving this state swaps the swing and stance roles (module docstring)."""


@dataclass(frozen=True)
class Sensors:
    """What the transitions read: time in the state, swing foot contact, CoM speed."""

    time_in_state_s: float
    swing_contact: bool
    com_speed_mps: float


@dataclass(frozen=True)
class PoseControlGraph:
    """A validated graph; :meth:`bind` turns role names into joint names for one leg."""

    name: str
    states: dict[str, PcgState]
    start: str

    @staticmethod
    def from_dict(data: dict) -> PoseControlGraph:
        """Build and validate a graph; errors name the state and the bad key or value."""
        states: dict[str, PcgState] = {}
        for raw in data.get("states", []):
            name = raw.get("name")
            if not name:
                raise ValueError(f"PCG {data.get('name')!r}: a state has no name")
            unknown = set(raw) - {"name", "pose", "until", "next", "mirror"}
            if unknown:
                raise ValueError(f"PCG state {name!r}: unknown keys {sorted(unknown)}")
            until = dict(raw.get("until", {}))
            if len(until) != 1 or next(iter(until)) not in CONDITIONS:
                raise ValueError(f"PCG state {name!r}: 'until' needs exactly one of "
                                 f"{CONDITIONS}, got {until}")
            pose = {k: float(v) for k, v in raw.get("pose", {}).items()}
            for joint in pose:
                _role_joint(joint)
            mirror = raw.get("mirror", False)
            if not isinstance(mirror, bool):
                raise ValueError(f"PCG state {name!r}: 'mirror' must be true or false, got {mirror!r}")
            states[name] = PcgState(name, pose, until, raw.get("next"), mirror)
        if not states:
            raise ValueError(f"PCG {data.get('name')!r} has no states")
        for st in states.values():
            if st.next is not None and st.next not in states:
                raise ValueError(f"PCG state {st.name!r}: next state {st.next!r} does not exist")
        start = data.get("start", next(iter(states)))
        if start not in states:
            raise ValueError(f"PCG {data.get('name')!r}: start state {start!r} does not exist")
        return PoseControlGraph(str(data.get("name", "pcg")), states, start)

    @staticmethod
    def load(path: str | Path) -> PoseControlGraph:
        """The graph of a YAML file, parsed once per process and version of the file (every
        stepping strategy of every trial loads its graphs; they are read-only)."""
        try:
            stat = Path(path).stat()
        except OSError:
            return _parse(str(path))  # load_yaml says what is wrong with it
        return _parse_version(str(Path(path).resolve()), stat.st_mtime_ns, stat.st_size)


def _parse(path: str) -> PoseControlGraph:
    return PoseControlGraph.from_dict(load_yaml(path, "pose control graph"))


@lru_cache(maxsize=32)
def _parse_version(path: str, mtime_ns: int, size_bytes: int) -> PoseControlGraph:
    """:func:`_parse`, cached by the file's path, modification time and size."""
    return _parse(path)


def _role_joint(role_name: str) -> tuple[str, str]:
    """Split ``swing_hip_flex`` into (``swing``, ``hip_flex``), checking the joint exists."""
    for prefix in ROLE_PREFIXES:
        if role_name.startswith(prefix):
            joint = role_name[len(prefix):]
            if N.side_name("left", joint) not in N.JOINT_NAMES:
                raise ValueError(f"PCG pose: unknown leg joint {joint!r} in {role_name!r}")
            return prefix[:-1], joint
    if role_name not in N.JOINT_NAMES:
        raise ValueError(f"PCG pose: {role_name!r} is neither a swing_/stance_ role nor a joint")
    return "", role_name


def bind_pose(pose: dict[str, float], swing_side: str) -> dict[str, float]:
    """Joint-name targets for a pose whose roles refer to ``swing_side``'s leg as swing."""
    stance_side = N.other_side(swing_side)
    out: dict[str, float] = {}
    for role_name, value in pose.items():
        role, joint = _role_joint(role_name)
        if role == "":
            out[joint] = value
        else:
            out[N.side_name(swing_side if role == "swing" else stance_side, joint)] = value
    return out


@dataclass
class PcgRunner:
    """Steps a graph through its states as its transition conditions fire."""

    graph: PoseControlGraph
    current: str | None = None
    entered_s: float = 0.0
    history: list[tuple[float, str]] = field(default_factory=list)
    mirrors: int = 0
    """How many ``mirror`` states have ended: odd means the roles are swapped."""

    def start(self, time_s: float) -> None:
        self.current, self.entered_s = self.graph.start, time_s
        self.history.append((time_s, self.current))

    @property
    def finished(self) -> bool:
        return self.current is None and bool(self.history)

    def state(self) -> PcgState | None:
        return None if self.current is None else self.graph.states[self.current]

    def update(self, time_s: float, swing_contact: bool, com_speed_mps: float) -> bool:
        """Advance if the current state's condition holds; True when a transition fired."""
        st = self.state()
        if st is None:
            return False
        sensors = Sensors(time_s - self.entered_s, swing_contact, com_speed_mps)
        if not _fires(st.until, sensors):
            return False
        self.mirrors += st.mirror
        self.current, self.entered_s = st.next, time_s
        self.history.append((time_s, self.current or "end"))
        return True


def _fires(until: dict[str, float | bool], s: Sensors) -> bool:
    (kind, value), = until.items()
    if kind == "time_s":
        return s.time_in_state_s >= float(value) - 1e-9
    if kind == "swing_contact":
        return s.swing_contact == bool(value)
    return s.com_speed_mps < float(value)
