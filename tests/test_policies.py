"""Bring your own policy (pushlab.control.policy): the shipped MLP as ONNX acts as the
original does, ONNX files that do not fit the environment are refused in one line, an
entry point runs, and the worked example trains, exports and compares a tiny policy."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import onnx
import pytest
from onnx import TensorProto, helper

from pushlab.control.offset_pd import N_JOINTS, OBS_DIM
from pushlab.control.policy import load_policy
from pushlab.control.ppo import DEFAULT_POLICY_DIR
from pushlab.rl.onnx_export import export_onnx

REPO = Path(__file__).resolve().parents[1]


def test_the_shipped_policy_as_onnx_acts_as_the_original(tmp_path: Path) -> None:
    original = load_policy(DEFAULT_POLICY_DIR)
    exported = load_policy(export_onnx(DEFAULT_POLICY_DIR, tmp_path / "ppo.onnx"))
    assert (exported.control_dt_s, exported.action_scale_rad) == (
        original.control_dt_s, original.action_scale_rad)
    rng = np.random.default_rng(0)
    for obs in rng.normal(0.0, 2.0, (20, OBS_DIM)).astype(np.float32):
        assert np.abs(exported.act(obs) - original.act(obs)).max() < 1e-5


def _identity_onnx(path: Path, n_in: int, n_out: int) -> Path:
    weight = helper.make_tensor("w", TensorProto.FLOAT, [n_in, n_out], [0.0] * (n_in * n_out))
    graph = helper.make_graph([helper.make_node("MatMul", ["obs", "w"], ["action"])], "g",
                              [helper.make_tensor_value_info("obs", TensorProto.FLOAT, [1, n_in])],
                              [helper.make_tensor_value_info("action", TensorProto.FLOAT, [1, n_out])],
                              [weight])
    onnx.save(helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)]), str(path))
    return path


@pytest.mark.parametrize(("n_in", "n_out", "named"), [(OBS_DIM + 1, N_JOINTS, "input"),
                                                       (OBS_DIM, N_JOINTS - 2, "output")])
def test_an_onnx_policy_of_the_wrong_shape_exits_2_naming_it(tmp_path, run_cli, n_in, n_out, named) -> None:
    path = _identity_onnx(tmp_path / "bad.onnx", n_in, n_out)
    code, stderr = run_cli("trial", "--strategy", "ppo", "--policy", str(path), "--impulse", "5")
    assert code == 2 and len(stderr.strip().splitlines()) == 1
    assert named in stderr and "bad.onnx" in stderr


def test_policy_for_a_strategy_without_one_exits_2(run_cli) -> None:
    code, stderr = run_cli("trial", "--strategy", "hip", "--policy", str(DEFAULT_POLICY_DIR),
                           "--impulse", "5")
    assert code == 2 and "--policy" in stderr


def test_an_entry_point_policy_runs_as_a_strategy(monkeypatch) -> None:
    from pushlab.sim.push import PushSpec
    from pushlab.trials.run import run_trial
    from pushlab.trials.spec import TrialSpec

    monkeypatch.chdir(REPO)
    monkeypatch.setattr(sys, "path", [p for p in sys.path if p not in ("", str(REPO))])
    spec = TrialSpec("ppo", PushSpec(0.0, 25.0, 0.2),
                     options={"policy": "examples.byo_policy:zero_policy"})
    result = run_trial(spec)
    assert result.record["recovered"], result.record  # the zero action holds a 5 kg m/s push


def test_the_worked_example_trains_exports_and_compares(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.syspath_prepend(str(REPO))
    from examples.byo_policy import main

    rows = main(tmp_path)
    assert [r["policy"] for r in rows] == ["safetensors", "onnx"]
    for r in rows:
        assert r["strategy"] == "ppo" and r["direction_deg"] == 0.0
        assert 0.0 <= r["success_rate"] <= 1.0 and r["max_impulse_kgms"] >= 0.0


def test_a_campaign_gives_a_learned_strategy_its_policy(tmp_path: Path) -> None:
    from pushlab.campaign.config import CampaignError, parse_config
    from pushlab.campaign.plan import make_plan

    pushes = [{"directions_deg": [0], "impulses_kgms": [5]}]
    onnx_path = export_onnx(DEFAULT_POLICY_DIR, tmp_path / "p.onnx")
    config = parse_config({"name": "byo", "strategies": ["hip", {"name": "ppo", "policy": str(onnx_path)}],
                           "pushes": pushes})
    specs = {t.spec.strategy: t.spec for t in make_plan(config).trials}
    assert specs["ppo"].options == {"policy": str(onnx_path.resolve())} and specs["hip"].options == {}
    assert parse_config(config.to_dict()) == config
    with pytest.raises(CampaignError, match=r"strategies\[0\]\.policy"):
        parse_config({"name": "x", "strategies": [{"name": "hip", "policy": str(onnx_path)}],
                      "pushes": pushes})
    with pytest.raises(CampaignError, match="appears twice"):
        parse_config({"name": "x", "strategies": ["ppo", {"name": "ppo", "policy": str(onnx_path)}],
                      "pushes": pushes})


def test_a_zero_residual_is_the_mixed_controller_bit_for_bit() -> None:
    from pushlab.control.policy import CallablePolicy
    from pushlab.control.residual import RESIDUAL_OBS_DIM, ResidualStrategy
    from pushlab.sim.push import PushSpec
    from pushlab.trials.registry import make_strategy
    from pushlab.trials.run import run_episode, stance_pose
    from pushlab.trials.spec import TrialSpec

    seen: list[int] = []

    def zero(obs: np.ndarray) -> np.ndarray:
        seen.append(len(obs))
        return np.zeros(N_JOINTS)

    spec = TrialSpec("mixed", PushSpec(-90.0, 300.0, 0.2), settle_s=1.0)
    residual = ResidualStrategy(stance_pose("nominal"), make_strategy, CallablePolicy(zero))
    with_zero, _ = run_episode(spec, residual)
    mixed, _ = run_episode(spec)
    assert seen and set(seen) == {RESIDUAL_OBS_DIM} and residual.picked is not None
    for name in ("qpos", "qvel", "ctrl"):
        assert np.array_equal(getattr(with_zero, name), getattr(mixed, name)), name
    pushed = ResidualStrategy(stance_pose("nominal"), make_strategy,
                              CallablePolicy(lambda obs: np.full(N_JOINTS, 0.5)))
    changed, _ = run_episode(spec, pushed)
    assert not np.array_equal(changed.ctrl, mixed.ctrl)
