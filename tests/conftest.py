"""Shared fixtures; MuJoCo runs headless."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import pytest

from pushlab.model.builder import load
from pushlab.sim.index import ModelIndex
from pushlab.trials.run import settled_state

STATE = mujoco.mjtState.mjSTATE_INTEGRATION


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
