"""The spec of a trial: everything that determines it, and its id (a hash of the spec)."""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field

import pushlab
from pushlab.sim.push import PushSpec
from pushlab.trials.registry import artifact_digest


@dataclass(frozen=True)
class TrialSpec:
    """Everything that determines a trial."""

    strategy: str
    push: PushSpec
    variant: str = "nominal"
    seed: int = 0
    latency_s: float | None = None
    """Delay from push start to the reaction; None means the push duration (paper VI)."""
    settle_s: float = 5.0
    init_noise_rad: float = 0.0
    """Std of a seeded perturbation of the stance joint angles (0: exactly quiescent)."""
    options: dict = field(default_factory=dict)
    """Strategy options (e.g. a control table path); part of the trial id, as are the
    contents of the files they name."""
    also_push: tuple[PushSpec, ...] = ()
    """Pushes after the first (e.g. during the gait, paper IV-C), in trial time; the
    reaction starts after the first, the verdict is judged after the last ends."""

    def __post_init__(self) -> None:
        for later in self.also_push:
            if later.start_s < self.push.start_s:
                raise ValueError(f"a later push starts at {later.start_s:g} s, before the "
                                 f"first ({self.push.start_s:g} s)")

    @property
    def pushes(self) -> tuple[PushSpec, ...]:
        """Every push of the trial, the first one first."""
        return (self.push, *self.also_push)

    @property
    def last_push_end_s(self) -> float:
        """When the last push ends: the verdict's settle time counts from here."""
        return max(p.end_s for p in self.pushes)

    @property
    def reaction_s(self) -> float:
        latency = self.push.duration_s if self.latency_s is None else self.latency_s
        return self.push.start_s + latency

    @property
    def end_s(self) -> float:
        return self.last_push_end_s + self.settle_s

    def to_dict(self) -> dict:
        """The spec as plain data; ``also_push`` only when there is one, so single-push
        trial ids are those of specs from before it existed."""
        out = asdict(self)
        if not self.also_push:
            del out["also_push"]
        return out

    @property
    def trial_id(self) -> str:
        """A hash of the spec, the pushlab version and the contents of the files the
        strategy reads (:func:`pushlab.trials.registry.artifact_digest`)."""
        blob = json.dumps([self.to_dict(), pushlab.__version__,
                           artifact_digest(self.strategy, self.options)], sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]
