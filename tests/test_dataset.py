"""Datasets: a 3-episode recipe built as LeRobot v3.0 (checked with pyarrow alone) and
exported as Minari (loaded with the real library); frames against the trial's MCAP log and
the ppo strategy's own observations; bad input; a killed build resumed."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from mcap.reader import make_reader

from pushlab.campaign.store import JOURNAL, Store
from pushlab.control.offset_pd import OBS_DIM
from pushlab.dataset.build import build, export, info
from pushlab.dataset.frames import ENV_ACTING, episode_frames, features
from pushlab.dataset.recipe import RecipeError, load_recipe, parse_recipe
from pushlab.log.mcap_log import _DP_QPOS, write_mcap
from pushlab.model.builder import load
from pushlab.model.names import JOINT_NAMES
from pushlab.rl.reward import REWARD_TERMS
from pushlab.sim.loop import FALL_TAIL_S
from pushlab.sim.push import PushSpec
from pushlab.trials.run import run_trial
from pushlab.trials.spec import TrialSpec

ROOT = Path(__file__).resolve().parents[1]
TINY = ROOT / "datasets" / "tiny.yaml"
FPS = 50
DECIMATION = 20  # 1 kHz physics / 50 Hz


@pytest.fixture(scope="module")
def lerobot_ds(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("ds") / "tiny-lerobot"
    result = build(TINY, out, "lerobot", workers=1, show_progress=False)
    assert result.episodes == 3 and Path(result.path) == out
    return out


def _table(path: Path) -> dict[str, np.ndarray]:
    t = pq.read_table(path)
    out = {}
    for name in t.column_names:
        col = t.column(name).combine_chunks()
        if hasattr(col.type, "list_size"):
            out[name] = col.flatten().to_numpy(zero_copy_only=False).reshape(len(col), col.type.list_size)
        else:
            out[name] = col.to_numpy(zero_copy_only=False)
    return out


def test_lerobot_layout_features_and_counts(lerobot_ds: Path) -> None:
    for rel in ("meta/info.json", "meta/stats.json", "meta/tasks.parquet",
                "meta/episodes/chunk-000/file-000.parquet", "data/chunk-000/file-000.parquet",
                "README.md", "campaign/trials.parquet"):
        assert (lerobot_ds / rel).is_file(), rel
    assert not list(lerobot_ds.parent.glob(".*partial*"))
    meta = json.loads((lerobot_ds / "meta/info.json").read_text())
    assert meta["codebase_version"] == "v3.0" and meta["fps"] == FPS
    data = _table(lerobot_ds / "data/chunk-000/file-000.parquet")
    episodes = _table(lerobot_ds / "meta/episodes/chunk-000/file-000.parquet")
    nq = load("nominal")[0].nq
    expected = {"observation.state": ("float32", (OBS_DIM,)), "action": ("float32", (len(JOINT_NAMES),)),
                "observation.qpos": ("float64", (nq,)), "next.reward": ("float32", (1,)),
                "next.reward_terms": ("float32", (len(REWARD_TERMS),)), "next.done": ("bool", (1,)),
                "privileged.cop_m": ("float32", (3,)), "timestamp": ("float32", (1,)),
                "index": ("int64", (1,)), "episode_index": ("int64", (1,)), "task_index": ("int64", (1,))}
    for name, (dtype, shape) in expected.items():
        assert meta["features"][name]["dtype"] == dtype and tuple(meta["features"][name]["shape"]) == shape
        assert data[name].dtype == np.dtype(dtype)
        assert data[name].shape[1:] == (() if shape == (1,) else shape)
    assert "action.env" not in meta["features"]  # ankle does not act through the environment
    n = len(data["index"])
    assert meta["total_frames"] == n and meta["total_episodes"] == 3
    recipe = load_recipe(TINY).campaign
    full_steps = round((0.2 + recipe.duration_s + recipe.settle_s) * 1000)  # push start 0.2 s
    assert np.array_equal(data["index"], np.arange(n))
    assert np.allclose(data["timestamp"], data["frame_index"] / FPS)
    assert np.allclose(data["next.reward"], data["next.reward_terms"].sum(axis=1), atol=1e-5)
    for e in range(3):
        rows = data["episode_index"] == e
        lo, hi = episodes["dataset_from_index"][e], episodes["dataset_to_index"][e]
        assert rows.sum() == episodes["length"][e] == hi - lo
        assert np.array_equal(data["frame_index"][rows], np.arange(hi - lo))
        done = data["next.done"][rows]
        assert done[-1] and not done[:-1].any()
        steps = episodes["physics_steps"][e]
        if data["next.terminated"][rows][-1]:  # the trial stopped FALL_TAIL_S after its fall
            assert steps < full_steps
            fall = steps - round(FALL_TAIL_S * 1000)
            assert (hi - lo - 1) * DECIMATION <= fall < (hi - lo) * DECIMATION
        else:
            assert hi - lo == (steps - 1) // DECIMATION
    fell = data["next.terminated"][data["next.done"]]
    assert fell.any() and not (fell & episodes["recovered"]).any()  # the 40 kg m/s push falls
    stats = json.loads((lerobot_ds / "meta/stats.json").read_text())
    assert np.allclose(stats["action"]["mean"], data["action"].mean(axis=0), rtol=1e-4, atol=1e-4)
    tasks = pq.read_table(lerobot_ds / "meta/tasks.parquet").to_pandas()
    assert list(tasks["task_index"]) == [0] and tasks.index[0] == load_recipe(TINY).task


def test_recovered_matches_the_campaign(lerobot_ds: Path) -> None:
    trials = pq.read_table(lerobot_ds / "campaign/trials.parquet").to_pandas()
    episodes = pq.read_table(lerobot_ds / "meta/episodes/chunk-000/file-000.parquet").to_pandas()
    assert list(episodes["trial_id"]) == list(trials["trial_id"])
    assert list(episodes["recovered"]) == list(trials["recovered"])
    assert sorted(trials["recovered"]) == [False, False, True]
    summary = info(lerobot_ds)
    assert (summary["episodes"], summary["recovered"], summary["fps"]) == (3, 1, FPS)


def test_frame_qpos_equals_the_mcap_state(lerobot_ds: Path, tmp_path: Path) -> None:
    episodes = pq.read_table(lerobot_ds / "meta/episodes/chunk-000/file-000.parquet").to_pandas()
    data = _table(lerobot_ds / "data/chunk-000/file-000.parquet")
    e = int(np.flatnonzero(~episodes["recovered"].to_numpy())[0])
    store = Store(lerobot_ds / "campaign" / JOURNAL)
    spec = store.specs([episodes["trial_id"][e]])[0]
    store.close()
    result = run_trial(spec)
    path = write_mcap(tmp_path / "trial.mcap", result)
    qpos_at: dict[int, list[float]] = {}
    with path.open("rb") as f:
        for _, channel, message in make_reader(f).iter_messages(topics=["/pushlab/state"]):
            assert channel.topic == "/pushlab/state"
            qpos_at[message.log_time] = json.loads(message.data)["qpos"]
    assert len(qpos_at) == result.episode.n_steps
    assert result.episode.n_physics_steps == episodes["physics_steps"][e]
    rows = data["episode_index"] == e
    for t_s, qpos in zip(data["timestamp"][rows], data["observation.qpos"][rows], strict=True):
        logged = np.array(qpos_at[round(float(t_s) * 1000) * 1_000_000])
        assert np.abs(qpos - logged).max() <= 0.5 * 10.0 ** -_DP_QPOS + 1e-12  # the log rounds


def test_minari_export_loads_with_minari(lerobot_ds: Path, tmp_path: Path,
                                         monkeypatch: pytest.MonkeyPatch) -> None:
    minari = pytest.importorskip("minari")
    out = tmp_path / "tiny-minari"
    result = export(lerobot_ds / "campaign", out, "minari", workers=1, show_progress=False)
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(out))
    ds = minari.load_dataset(result.dataset_id)
    data = _table(lerobot_ds / "data/chunk-000/file-000.parquet")
    assert ds.total_episodes == 3 and ds.total_steps == len(data["index"]) == result.frames
    env = ds.recover_environment()
    assert env.unwrapped.action_mode == "torque"
    meta = list(ds.storage.get_episode_metadata(range(3)))
    trials = pq.read_table(lerobot_ds / "campaign/trials.parquet").to_pandas()
    assert [m["recovered"] for m in meta] == list(trials["recovered"])
    for ep in ds.iterate_episodes():
        rows = data["episode_index"] == ep.id
        n = rows.sum()
        assert ep.observations.shape == (n + 1, OBS_DIM) and ep.actions.shape == (n, len(JOINT_NAMES))
        # re-simulated from the journal: the same frames as the build's, bit for bit
        assert np.array_equal(ep.observations[:-1], data["observation.state"][rows])
        assert np.array_equal(ep.actions, data["action"][rows])
        assert np.array_equal(ep.infos["qpos"][:-1], data["observation.qpos"][rows])
        assert all(env.observation_space.contains(o) for o in ep.observations)
        assert all(env.action_space.contains(a) for a in ep.actions)
        assert ep.terminations[-1] == data["next.terminated"][rows][-1]
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    env.close()


def test_ppo_frames_hold_the_policy_observation_and_action() -> None:
    from pushlab.control.mlp_policy import MLPPolicy

    seen: list[tuple[np.ndarray, np.ndarray]] = []
    act = MLPPolicy.act

    def spy(self: MLPPolicy, obs: np.ndarray) -> np.ndarray:
        out = act(self, obs)
        seen.append((obs.copy(), out.copy()))
        return out

    spec = TrialSpec("ppo", PushSpec(-90.0, 150.0), settle_s=0.5)
    model = load("nominal")[0]
    feats = features(("state", "reward", "privileged"), "ppo" in ENV_ACTING, model.nq, model.nv)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(MLPPolicy, "act", spy)
        result = run_trial(spec)
    ticks = len(seen)
    frames = episode_frames(result.episode, spec, FPS, feats)
    first = round(spec.reaction_s * FPS)  # the policy ticks every frame from the reaction
    obs, env_action = frames.columns["observation.state"], frames.columns["action.env"]
    assert ticks >= frames.n_frames - first
    for j in range(frames.n_frames - first):
        assert np.array_equal(obs[first + j], seen[j][0])
        assert np.allclose(env_action[first + j], seen[j][1], atol=1e-6)
    assert not env_action[:first].any()


@pytest.mark.parametrize("case", ["format", "journal", "fps", "key", "out"])
def test_bad_input_exits_2_and_writes_nothing(case: str, tmp_path: Path, run_cli) -> None:
    out = tmp_path / "ds"
    args = ["dataset", "build", str(TINY), "--out", str(out)]
    if case == "format":
        args += ["--format", "hdf5"]
    elif case == "journal":
        (tmp_path / "camp").mkdir()
        args = ["dataset", "export", str(tmp_path / "camp"), "--out", str(out)]
    elif case == "fps":
        args += ["--fps", "7"]
    elif case == "key":
        bad = tmp_path / "bad.yaml"
        bad.write_text(TINY.read_text() + "fsp: 50\n")
        args[2] = str(bad)
    else:
        out.mkdir()
        (out / "keep.txt").write_text("x")
    before = sorted(p.name for p in tmp_path.rglob("*"))
    code, err = run_cli(*args)
    assert code == 2
    assert len(err.strip().splitlines()) == 1
    named = {"format": "hdf5", "journal": "journal", "fps": "7", "key": "'fsp'", "out": "not empty"}
    assert named[case] in err
    assert sorted(p.name for p in tmp_path.rglob("*")) == before


def test_recipe_refuses_unknown_keys_in_random_pushes() -> None:
    raw = {"name": "x", "strategies": ["ankle"],
           "pushes": [{"random": {"count": 2, "directions_deg": [0, 90], "impulses_kgms": [1, 2],
                                  "seeds": 3}}]}
    with pytest.raises(RecipeError, match=r"pushes\[0\].random.seeds"):
        parse_recipe(raw)
    raw["pushes"][0]["random"].pop("seeds")
    recipe = parse_recipe(raw)
    assert len(recipe.campaign.pushes) == 2 and recipe.fps == FPS


def test_a_killed_build_resumes(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    out = tmp_path / "ds"
    work = tmp_path / ".ds.partial"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-m", "pushlab", "dataset", "build", str(TINY), "--out",
                             str(out), "--workers", "1"], env=env, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    deadline = time.monotonic() + 120
    while not list((work / "episodes").glob("*.parquet")) and time.monotonic() < deadline:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not out.exists() and work.is_dir()
    done = Store(work / "campaign" / JOURNAL)
    journalled = len(done.done_ids())
    done.close()
    import pushlab.engine.executor as executor

    ran = []
    monkeypatch.setattr(executor, "run_trial", lambda spec: ran.append(spec) or run_trial(spec))
    result = build(TINY, out, "lerobot", resume=True, workers=1, show_progress=False)
    assert result.episodes == 3 and not work.exists()
    assert len(ran) == 3 - journalled
    episodes = pq.read_table(out / "meta/episodes/chunk-000/file-000.parquet").to_pandas()
    trials = pq.read_table(out / "campaign/trials.parquet").to_pandas()
    assert list(episodes["recovered"]) == list(trials["recovered"])
