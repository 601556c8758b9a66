"""Property-based fuzzing of what a user types and writes (issue 35): every CLI number and
every config key of campaigns, step searches, refinements, Table I, PPO training and
dataset recipes. Any
input either runs or exits 2 with one ``error:`` line naming the value, never a traceback,
never a partial output folder.

Runs that would simulate for long are cut at the validation boundary: the command's worker
function is replaced by one that records what it was given, and the test checks that what
passed validation is within the documented bounds (:mod:`pushlab.search.bounds`). Campaigns
run end to end with real trials, kept short (a 0.02 s judging time). ``make test`` runs the
"fast" profile; ``pytest tests/test_fuzz.py --hypothesis-profile slow`` runs 20x more.
"""

from __future__ import annotations

import math
import tempfile
from contextlib import contextmanager
from pathlib import Path
from unittest import mock

import yaml
from cli_in_process import CliRun, assert_one_line_exit_2, run_cli
from hypothesis import event, given, settings
from hypothesis import strategies as st

from pushlab.campaign.config import CampaignError, load_config
from pushlab.dataset.recipe import load_recipe
from pushlab.model.params import variant_params
from pushlab.rl.config import load_config as load_train_config
from pushlab.search import bounds
from pushlab.search.refine import load_refine_config
from pushlab.search.steps import load_config as load_steps_config
from pushlab.search.table1 import load_table1_config
from pushlab.validate import InputError

DT_S = variant_params("nominal").timestep_s
EDGE_NUMBERS = [0, -0.0, 1e-320, 0.0004, 0.001, 0.0015, 0.02, 0.2, 1, 5, 60, 61, 180, -180, 540, 1e6,
                1e7, 1e300, 1e308, -1, -1e308, math.nan, math.inf, -math.inf]
numbers = st.one_of(st.sampled_from(EDGE_NUMBERS), st.floats(), st.integers(-10**20, 10**20))
number_text = st.one_of(numbers.map(repr), st.sampled_from(["1e-6", "abc", "", " ", "1,2", "0x10", "--x"]))


def mostly(*valid: object) -> st.SearchStrategy[str]:
    """An option's text: three times in four one of ``valid`` (or a float in a valid
    range), else anything number-like."""
    good = st.one_of(*[v if isinstance(v, st.SearchStrategy) else st.just(v) for v in valid])
    good = good.map(lambda x: x if isinstance(x, str) else repr(x))
    return st.one_of(good, good, good, number_text)


def biased(valid: st.SearchStrategy, wild: st.SearchStrategy) -> st.SearchStrategy:
    """Three times in four ``valid``, else ``wild``: so that whole configs pass validation
    often enough for the accepted path to be exercised too."""
    return st.one_of(valid, valid, valid, wild)


angles_ok = st.floats(-1e9, 1e9)
impulses_ok = st.floats(0, 400)
values = st.one_of(numbers, st.text(max_size=4), st.none(), st.booleans(),
                   st.lists(numbers, max_size=3), st.dictionaries(st.text(max_size=3), numbers, max_size=2))


def _e2e_examples() -> int:
    """End-to-end examples: a fifth of the profile's (each simulates a few trials)."""
    return max(3, settings().max_examples // 5)


class AcceptedError(Exception):
    """Raised by a stand-in for a command's work: the input passed validation (not an error)."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__("accepted")
        self.given = (args, kwargs)


@contextmanager
def stand_in(target: str):
    """Replace ``target`` (a dotted name) with a function that raises :class:`AcceptedError`."""
    def accept(*args, **kwargs):
        raise AcceptedError(*args, **kwargs)
    with mock.patch(target, accept):
        yield


def _ran_or_refused(run: CliRun, args: list[str]) -> AcceptedError | None:
    """The AcceptedError of a run that passed validation, else check a one-line refusal that
    names an option or a value of ``args``."""
    if isinstance(run.escaped, AcceptedError):
        event("accepted")
        return run.escaped
    assert run.escaped is None, f"traceback: {run.escaped!r}"
    if run.code == 0:
        event("ran")
        return None
    assert_one_line_exit_2(run)
    line = run.lines[0]
    assert "got" in line or any(a in line for a in args if len(a.strip()) > 1), line
    event("refused")
    return None


# -- CLI numbers -----------------------------------------------------------------------------


@given(direction=mostly(st.floats(-1e12, 1e12), 0.0, 180.0), amount=mostly(st.floats(0, 600), 1e-6, 0),
       use_force=st.booleans(), duration=mostly(0.001, 0.0015, 0.2, st.floats(0.0005, 6)),
       settle=mostly(5.0, 0.5, 60.0, st.floats(0, 70)), noise=mostly(0.0, 0.01, st.floats(0, 4)),
       seed=st.sampled_from(["0", "7", "-1", "1e3", "x"]),
       kind=st.sampled_from(["force", "kick", "shove"]),
       strategy=st.sampled_from(["stance", "ankle", "nope"]))
def test_trial_options(direction, amount, use_force, duration, settle, noise, seed, kind, strategy) -> None:
    args = ["--direction", direction, "--force" if use_force else "--impulse", amount, "--duration",
            duration, "--settle", settle, "--noise", noise, "--seed", seed, "--kind", kind,
            "--strategy", strategy]
    with stand_in("pushlab.trials.run.run_trial"):
        accepted = _ran_or_refused(run_cli("trial", *args), args)
    if accepted is not None:
        spec = accepted.given[0][0]
        push = spec.push
        assert -180.0 < push.direction_deg <= 180.0
        assert DT_S <= push.duration_s <= spec.settle_s <= bounds.MAX_SETTLE_S
        assert 0.0 <= push.impulse_kgms <= bounds.impulse_ceiling_kgms(spec.variant) * (1 + 1e-12)
        assert 0.0 <= spec.init_noise_rad <= math.pi


@given(directions=st.lists(mostly(st.floats(-1e9, 1e9)), min_size=1, max_size=3).map(",".join),
       duration=mostly(0.2, 0.001, st.floats(0, 70)), latency=mostly(0.0, 0.2, st.floats(0, 70)),
       steps=st.sampled_from(["0", "1", "2", "N", "-1", "x", "1.5"]))
def test_limits_options(directions, duration, latency, steps) -> None:
    """``limits`` is analytic: every accepted input really runs."""
    args = ["--directions", directions, "--duration", duration, "--latency", latency, "--steps", steps]
    run = run_cli("limits", *args, "--json")
    assert _ran_or_refused(run, args) is None


@given(command=st.sampled_from(["maxpush", "compare", "bench", "rl-eval"]),
       a=mostly(1.0, 5.0, st.floats(0, 600)), b=mostly(5.0, 45.0, st.floats(0, 600)),
       directions=st.lists(mostly(st.floats(-1e9, 1e9)), min_size=1, max_size=2).map(",".join),
       workers=st.sampled_from(["1", "2", "0", "100000", "x"]))
def test_search_options(command, a, b, directions, workers) -> None:
    calls = {
        "maxpush": (["maxpush", "--tol", a, "--grid", b, "--directions", directions, "--workers", workers],
                    "pushlab.search.maxpush.maxpush"),
        "compare": (["compare", "--low", a, "--high", b, "--directions", directions, "--workers", workers],
                    "pushlab.rl.compare.compare"),
        "bench": (["bench", "--impulse", a], "pushlab.trials.bench.bench"),
        "rl-eval": (["rl", "eval", "--policy", "policies/ppo", "--impulses", a, "--settle", b,
                     "--directions", directions], "pushlab.rl.train.evaluate"),
    }
    args, target = calls[command]
    with stand_in(target):
        _ran_or_refused(run_cli(*args), args)


# -- campaign configs ---------------------------------------------------------------------------


def _axis():
    return st.one_of(st.fixed_dictionaries({"start": numbers, "stop": numbers, "step": numbers}), values)


pushes = st.one_of(
    st.fixed_dictionaries({"directions_deg": biased(st.lists(angles_ok, min_size=1, max_size=3),
                                                    st.one_of(st.lists(numbers, max_size=3), values)),
                           "impulses_kgms": biased(st.lists(impulses_ok, min_size=1, max_size=3),
                                                   st.one_of(st.lists(numbers, max_size=3), values))}),
    st.fixed_dictionaries({"force_grid": st.fixed_dictionaries({"fx_n": _axis(), "fy_n": _axis()})}),
    st.fixed_dictionaries({"maxpush": st.fixed_dictionaries(
        {"directions_deg": st.lists(numbers, max_size=2)},
        optional={"tol_kgms": numbers, "grid_kgms": numbers, "start_kgms": numbers,
                  "max_kgms": numbers})}),
    values)
campaigns = st.fixed_dictionaries(
    {"name": biased(st.just("fuzz"), values),
     "strategies": biased(st.just(["stance"]), st.one_of(
         st.lists(st.sampled_from(["stance", "ankle", "nope"]), max_size=2), values)),
     "pushes": biased(st.lists(pushes, min_size=1, max_size=2), values)},
    optional={"variants": biased(st.just(["nominal", "shank-106"]), st.one_of(
                  st.lists(st.sampled_from(["nominal", "shank-106", "x"]), max_size=2), values)),
              "duration_s": biased(st.floats(0.001, 1), numbers),
              "settle_s": biased(st.floats(1, 60), numbers),
              "push_kind": st.sampled_from(["force", "kick", 1]),
              "seeds": biased(st.just([0, 1]), st.one_of(
                  st.lists(st.one_of(st.integers(-2, 3), numbers), max_size=2), values)),
              "init_noise_rad": biased(st.floats(0, 3), numbers),
              "logging": st.sampled_from(["none", "all", "loud"]),
              "colour": values})


def _yaml(directory: Path, name: str, document: object) -> Path:
    path = directory / name
    path.write_text(yaml.safe_dump(document, allow_unicode=True))
    return path


@given(config=campaigns)
def test_campaign_configs_parse_or_name_the_value(config) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        try:
            cfg = load_config(_yaml(Path(tmp), "c.yaml", config))
        except CampaignError as e:
            assert "\n" not in str(e) and str(e)
            event("refused")
            return
    event("parsed")
    assert DT_S <= cfg.duration_s <= cfg.settle_s <= bounds.MAX_SETTLE_S
    for entry in cfg.pushes:
        directions = getattr(entry, "directions_deg", [])
        assert all(-180.0 < d <= 180.0 for d in directions)
        ceiling = min(bounds.impulse_ceiling_kgms(v) for v in cfg.variants)
        assert all(0.0 <= x <= ceiling for x in getattr(entry, "impulses_kgms", []))


short_campaigns = st.fixed_dictionaries(
    {"name": st.just("fuzz"), "strategies": st.just(["stance"]),
     "pushes": st.lists(st.fixed_dictionaries({
         "directions_deg": st.lists(numbers, min_size=1, max_size=2),
         "impulses_kgms": st.lists(st.one_of(st.sampled_from([0, 1e-6, 2.5, 1e308, -1, math.nan]), numbers),
                                   min_size=1, max_size=2)}), min_size=1, max_size=1),
     "settle_s": st.sampled_from([0.02, 0.02, 0.02, 0, -1, 1e9, math.nan, "soon"]),
     "duration_s": st.sampled_from([0.001, 0.0015, 0.01, 0.02, 0.0004, 1e-320, 0.2, 1e7, math.inf])})


@settings(max_examples=_e2e_examples())
@given(config=short_campaigns)
def test_campaigns_run_whole_or_leave_nothing(config) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "o"
        run = run_cli("campaign", str(_yaml(Path(tmp), "c.yaml", config)), "--out", str(out),
                      "--workers", "1", "--json")
        assert run.escaped is None, f"traceback: {run.escaped!r}"
        if run.code == 2:
            assert_one_line_exit_2(run)
            assert not out.exists()
            event("refused")
            return
        assert run.code == 0, run.stderr
        event("ran")
        assert {p.name for p in out.iterdir()} == {"campaign.yaml", "journal.sqlite", "plots",
                                                  "report.md", "trials.parquet"}


# -- search, refinement, Table I and training configs ---------------------------------------------


grid = biased(st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.integers(2, 101)).map(list),
              st.one_of(st.tuples(numbers, numbers, st.one_of(st.integers(-2, 200), numbers)).map(list),
                        values))
step_searches = st.fixed_dictionaries(
    {"samples": biased(st.lists(st.fixed_dictionaries(
        {"direction_deg": biased(angles_ok, numbers),
         "impulses_kgms": biased(st.lists(st.floats(1, 400), min_size=1, max_size=2),
                                 st.one_of(st.lists(numbers, max_size=2), values)),
         "theta_s_rad": grid, "theta_l_rad": grid}), min_size=1, max_size=2), values)},
    optional={"strategy": st.sampled_from(["single-step", "double-step", 3]),
              "variant": st.sampled_from(["nominal", "x"]), "refine_rounds": numbers, "depth": values})
force_axis = biased(st.fixed_dictionaries({"start": st.just(-100), "stop": st.just(100),
                                           "step": st.sampled_from([50, 100, 200])}), _axis())
refinements = st.fixed_dictionaries(
    {"strategy": st.sampled_from(["single-step", "single-step", "double-step", "ankle", None]),
     "table": st.sampled_from(["policies/single-step.json", "policies/single-step.json", 5]),
     "domains": st.sampled_from(["policies/domains.json", "policies/domains.json", None]),
     "fx_n": force_axis, "fy_n": force_axis},
    optional={"variant": st.sampled_from(["nominal", "x"]), "duration_s": numbers,
              "window_rad": st.one_of(st.lists(numbers, max_size=3), values),
              "window_cells": st.one_of(st.lists(st.integers(-1, 500), max_size=3), values),
              "search_refine_rounds": numbers, "rounds": numbers,
              "maxpush_directions_deg": st.one_of(st.lists(numbers, max_size=2), values)})
tables = st.fixed_dictionaries(
    {}, optional={"strategy": st.sampled_from(["mixed", 1]), "variant": st.sampled_from(["nominal", "x"]),
                  "directions_deg": biased(st.dictionaries(st.sampled_from(["forward", "side"]),
                                                           biased(angles_ok, numbers), min_size=1,
                                                           max_size=2), values),
                  "tol_kgms": biased(st.floats(0.1, 10), numbers),
                  "grid_kgms": biased(st.floats(0.1, 10), numbers)})
trainings = st.fixed_dictionaries(
    {}, optional={"seed": numbers, "total_timesteps": numbers,
                  "n_envs": st.one_of(st.integers(-1, 999), numbers),
                  "env": st.fixed_dictionaries({}, optional={
                      "duration_s": numbers, "settle_s": numbers, "control_dt_s": numbers,
                      "direction_range_deg": st.lists(numbers, max_size=3),
                      "push_start_range_s": st.lists(numbers, max_size=3), "variant": values}),
                  "curriculum": st.fixed_dictionaries({}, optional={
                      "impulse_min_kgms": numbers, "impulse_max_start_kgms": numbers,
                      "impulse_max_end_kgms": numbers, "ramp_fraction": numbers}),
                  "eval": st.fixed_dictionaries({}, optional={
                      "directions_deg": st.lists(numbers, max_size=2),
                      "impulses_kgms": st.lists(numbers, max_size=2), "settle_s": numbers}),
                  "ppo": st.fixed_dictionaries({}, optional={"gamma": numbers, "batch_size": numbers})})

random_pushes = st.fixed_dictionaries(
    {"count": biased(st.integers(1, 5), numbers),
     "directions_deg": biased(st.just([-180, 180]), st.lists(numbers, max_size=3)),
     "impulses_kgms": biased(st.just([10, 40]), st.lists(numbers, max_size=3))},
    optional={"seed": numbers, "spread": values})
recipes = st.fixed_dictionaries(
    {"name": st.sampled_from(["tiny-fuzz", "tiny-fuzz", "Bad Name", 3]),
     "strategies": biased(st.just(["ankle"]), st.lists(st.sampled_from(["ankle", "nope", 1]), max_size=2)),
     "pushes": biased(st.lists(st.fixed_dictionaries({"random": random_pushes}), min_size=1, max_size=2),
                      values)},
    optional={"fps": biased(st.sampled_from([50, 100, 1000]), numbers), "settle_s": numbers,
              "fields": biased(st.just(["state", "reward"]), st.lists(st.text(max_size=5), max_size=2)),
              "duration_s": numbers, "fsp": values})

LOADERS = {"search-steps": (step_searches, load_steps_config), "refine": (refinements, load_refine_config),
           "table1": (tables, load_table1_config), "rl-train": (trainings, load_train_config),
           "dataset": (recipes, load_recipe)}


def _command(kind: str, config: Path, out: Path) -> list[str]:
    return {"search-steps": ["search-steps", str(config), "--out", str(out / "t.json")],
            "refine": ["refine", str(config), "--out", str(out)],
            "table1": ["table1", "--config", str(config)],
            "rl-train": ["rl", "train", "--config", str(config), "--out", str(out)],
            "dataset": ["dataset", "build", str(config), "--out", str(out), "--format", "lerobot"]}[kind]


@given(data=st.data(), kind=st.sampled_from(sorted(LOADERS)))
def test_search_and_training_configs_load_or_exit_2_leaving_nothing(data, kind) -> None:
    """A bad config: its loader names the value in one line and the command exits 2 before
    writing anything. A good one is only loaded (validation only: its work runs for hours)."""
    document, loader = data.draw(LOADERS[kind][0], label="config"), LOADERS[kind][1]
    with tempfile.TemporaryDirectory() as tmp:
        config, out = _yaml(Path(tmp), "c.yaml", document), Path(tmp) / "o"
        try:
            loader(config)
        except InputError as e:
            assert "\n" not in str(e) and str(e)
            assert_one_line_exit_2(run_cli(*_command(kind, config, out)))
            assert not out.exists()
            event(f"{kind} refused")
            return
        event(f"{kind} loaded")


@given(content=st.one_of(st.binary(max_size=64), st.text(max_size=64).map(str.encode)),
       kind=st.sampled_from([*sorted(LOADERS), "campaign"]))
def test_any_bytes_as_a_config_load_or_are_refused(content: bytes, kind: str) -> None:
    loader = load_config if kind == "campaign" else LOADERS[kind][1]
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "c.yaml"
        path.write_bytes(content)
        try:
            loader(path)
        except InputError as e:
            assert "\n" not in str(e) and str(e)
