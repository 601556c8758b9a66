"""Shared fixtures; MuJoCo runs headless."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import pytest
from hypothesis import HealthCheck, settings

from pushlab.model.builder import load
from pushlab.sim.index import ModelIndex
from pushlab.trials.run import settled_state

STATE = mujoco.mjtState.mjSTATE_INTEGRATION

settings.register_profile("fast", max_examples=12, deadline=None, print_blob=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("slow", max_examples=400, deadline=None, print_blob=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("fast")
"""Property tests run 12 examples each in ``make test``; ``pytest --hypothesis-profile slow``
runs 400 (tests/test_fuzz.py scales its end-to-end campaigns from these)."""


@pytest.fixture(scope="session")
def model() -> mujoco.MjModel:
    return load("nominal")[0]


@pytest.fixture(scope="session")
def ix(model: mujoco.MjModel) -> ModelIndex:
    return ModelIndex.of(model)


@pytest.fixture()
def settled(model: mujoco.MjModel) -> mujoco.MjData:
    """A fresh MjData in the settled quiescent stance, forward-computed."""
    data = mujoco.MjData(model)
    mujoco.mj_setState(model, data, settled_state("nominal")[0], STATE)
    mujoco.mj_forward(model, data)
    return data


@pytest.fixture()
def run_cli(monkeypatch, capsys):
    """Run ``pushlab ARGS...`` in-process; returns (exit code, stderr)."""
    from pushlab.cli import main

    def run(*args: str) -> tuple[int, str]:
        monkeypatch.setattr("sys.argv", ["pushlab", *args])
        try:
            main()
        except SystemExit as e:
            return int(e.code or 0), capsys.readouterr().err
        return 0, capsys.readouterr().err

    return run
