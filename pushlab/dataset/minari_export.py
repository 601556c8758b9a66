"""Minari datasets (the optional extra ``pushlab[minari]``), written through Minari itself.

The dataset is created by ``minari.create_dataset_from_buffers`` (Arrow storage, no jax, no
h5py) with the ``env_spec`` of ``pushlab/PushRecovery-v0`` configured like the recipe
(variant, push duration, settle time, control period ``1 / fps``, and ``action_mode``:
``offset`` where every strategy acts through the environment, else ``torque``), so its
spaces contain the data and ``dataset.recover_environment()`` builds that environment with
only pushlab installed. Episodes are then appended one at a time (``update_episodes``).

An episode of ``n`` frames has ``n + 1`` observations; ``actions`` are the environment's
(``action.env`` or the torques); ``infos[key][j]`` describes observation ``j`` (``qpos``,
``qvel``, ``torque_nm`` where the actions are not the torques, the privileged keys,
``phase_index`` of shape (1,)), except ``reward_terms[j]``, the terms of the transition that
led to it (zeros at ``j = 0``), as gymnasium's step info.
Each episode's ``metadata.json`` holds the trial id, spec and outcome. The datasets root is
the output folder: ``MINARI_DATASETS_PATH=DIR`` and ``minari.load_dataset(ID)``.
"""

from __future__ import annotations

import dataclasses
import os
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import gymnasium as gym
import numpy as np

import pushlab
import pushlab.rl
from pushlab.dataset.frames import Feature
from pushlab.dataset.shard import Shard

ENV_ID = "pushlab/PushRecovery-v0"


def env_spec(variant: str, fps: int, duration_s: float, settle_s: float,
             action_mode: str) -> gym.envs.registration.EnvSpec:
    """The registered environment's spec with the dataset's settings as its kwargs."""
    kwargs = {"variant": variant, "duration_s": duration_s, "settle_s": settle_s,
              "control_dt_s": 1.0 / fps, "action_mode": action_mode}
    return dataclasses.replace(gym.spec(ENV_ID), kwargs=kwargs)


@contextmanager
def datasets_root(root: Path) -> Iterator[None]:
    """Point Minari at ``root`` (``MINARI_DATASETS_PATH``) for the duration."""
    before = os.environ.get("MINARI_DATASETS_PATH")
    os.environ["MINARI_DATASETS_PATH"] = str(root)
    try:
        yield
    finally:
        if before is None:
            os.environ.pop("MINARI_DATASETS_PATH")
        else:
            os.environ["MINARI_DATASETS_PATH"] = before


def _info_key(name: str) -> str:
    return name.removeprefix("privileged.").removeprefix("observation.")


class MinariWriter:
    """Streams episodes (shards) into a Minari dataset ``dataset_id`` under ``root``."""

    def __init__(self, root: Path, dataset_id: str, feats: list[Feature], spec: gym.envs.registration.EnvSpec,
                 description: str) -> None:
        import minari

        self.root, self.dataset_id, self.feats = root.resolve(), dataset_id, feats
        self.env_action = spec.kwargs["action_mode"] == "offset"
        self.action_key = "action.env" if self.env_action else "action"
        self.phases: list[str] = []
        self.episodes = self.frames = 0
        self.root.mkdir(parents=True, exist_ok=True)
        with datasets_root(self.root), warnings.catch_warnings():
            warnings.filterwarnings("ignore", "`(code_permalink|author_email)` is set to None")
            self.dataset = minari.create_dataset_from_buffers(
                dataset_id, [], env=spec, eval_env=spec, algorithm_name="pushlab strategies (README.md)",
                author="pushlab", code_permalink=None, description=description,
                data_format="arrow", requirements=[f"pushlab>={pushlab.__version__}"])

    def _phase_index(self, names: list[str]) -> np.ndarray:
        for name in names:
            if name not in self.phases:
                self.phases.append(name)
        return np.array([self.phases.index(n) for n in names], dtype=np.int64)

    def _with_final(self, shard: Shard, name: str) -> np.ndarray:
        values = shard.column(name)
        final = np.asarray(shard.meta["final"][name], dtype=values.dtype)
        return np.concatenate([values, final.reshape(1, *values.shape[1:])])

    def add(self, shard: Shard) -> None:
        """Append one episode."""
        from minari.data_collector import EpisodeBuffer

        names = {f.name for f in self.feats}
        n = shard.n_frames
        infos: dict[str, np.ndarray] = {}
        for f in self.feats:
            if f.name in shard.meta["final"] and f.name not in ("observation.state", self.action_key):
                key = "torque_nm" if f.name == "action" else _info_key(f.name)
                infos[key] = self._with_final(shard, f.name)
        if "next.reward_terms" in names:
            terms = shard.column("next.reward_terms")
            infos["reward_terms"] = np.concatenate([np.zeros((1, terms.shape[1]), terms.dtype), terms])
        phases = [*shard.column("phase").tolist(), shard.meta["final_phase"]]
        infos["phase_index"] = self._phase_index(phases).reshape(-1, 1)  # Minari 0.5.4 reads no 1-D info
        actions = shard.column(self.action_key)
        rewards = shard.column("next.reward") if "next.reward" in names else np.zeros(n, np.float32)
        buf = EpisodeBuffer(id=self.episodes, observations=self._with_final(shard, "observation.state"),
                            actions=actions, rewards=rewards, terminations=shard.column("next.terminated"),
                            truncations=shard.column("next.truncated"), infos=infos)
        rec = shard.meta["record"]
        with datasets_root(self.root):
            self.dataset.storage.update_episodes([buf])
            self.dataset.storage.update_episode_metadata([{
                "trial_id": rec["trial_id"], "strategy": rec["strategy"], "recovered": bool(rec["recovered"]),
                "failure_reason": rec["failure_reason"], "steps_taken": rec["steps_taken"],
                "physics_steps": shard.meta["physics_steps"], "spec": shard.meta["spec"]}], [self.episodes])
        self.episodes += 1
        self.frames += n

    def close(self, extra: dict) -> None:
        """Record pushlab's metadata (``extra`` plus the phase names) in the dataset's."""
        with datasets_root(self.root):
            self.dataset.storage.update_metadata({"pushlab": {**extra, "phases": self.phases}})
