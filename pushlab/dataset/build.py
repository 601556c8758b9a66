"""Build a dataset from a recipe, or export one from an existing campaign.

``build`` runs the recipe as a campaign (journal, progress bar, ``--resume``) whose workers
write each finished trial's frames as a shard (:mod:`pushlab.dataset.shard`); the shards are
then streamed, in plan order, into the format's writer. Everything happens in a hidden
work folder beside the output, ``.NAME.partial/`` (``campaign/``, ``episodes/``,
``dataset/``, ``build.json``), and ``dataset/`` is renamed to the output only when complete,
so a killed build leaves no half dataset and ``--resume`` continues it from the journal.

``export`` does the same for a campaign folder: its trials (``trials.parquet`` order) are
re-simulated from their journalled specs (trials are deterministic), or read from its
shards when the campaign was a dataset build's. MCAP logs are not read: they round
the state, and the observation needs the exact state.
"""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import pandas as pd
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

from pushlab.campaign.config import CampaignError, load_config
from pushlab.campaign.run import run_campaign
from pushlab.campaign.store import JOURNAL, Store
from pushlab.dataset.card import dataset_card
from pushlab.dataset.frames import ENV_ACTING, Feature, decimation, episode_frames, features
from pushlab.dataset.recipe import Recipe, load_recipe, recipe_of_campaign
from pushlab.dataset.shard import read_shard, shard_path, write_shard
from pushlab.engine.executor import check_engine, make_executor
from pushlab.engine.ordered import map_in_order
from pushlab.model.builder import load
from pushlab.trials.run import TrialResult, run_trial
from pushlab.trials.spec import TrialSpec

FORMATS = ("lerobot", "minari")
INFO_FILE = "pushlab-dataset.json"
"""Written at the top of every export: what ``pushlab dataset info`` reads."""


@dataclass(frozen=True)
class DatasetResult:
    """What an export produced; ``to_dict`` is the CLI's ``--json`` output."""

    format: str
    path: str
    dataset_id: str
    episodes: int
    frames: int
    fps: int

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class EpisodeSink:
    """A campaign worker's sink: a finished trial's frames as a shard (picklable)."""

    directory: str
    fps: int
    feats: tuple[Feature, ...]

    def __call__(self, result: TrialResult) -> None:
        frames = episode_frames(result.episode, result.spec, self.fps, list(self.feats))
        write_shard(Path(self.directory), result.spec.trial_id, frames,
                    {"trial_id": result.spec.trial_id, "spec": result.spec.to_dict(),
                     "record": result.record, "physics_steps": result.episode.n_physics_steps})


def _resimulate(job: tuple[TrialSpec, EpisodeSink]) -> str:
    spec, sink = job
    sink(run_trial(spec))
    return spec.trial_id


@dataclass(frozen=True)
class _Plan:
    """A validated export: recipe, format, rate, fields, paths."""

    recipe: Recipe
    fmt: str
    fps: int
    feats: list[Feature]
    action_mode: str
    out: Path
    work: Path

    @property
    def dataset_id(self) -> str:
        return f"pushlab/{self.recipe.name}" + ("-v0" if self.fmt == "minari" else "")


def _check_format(fmt: str) -> None:
    if fmt not in FORMATS:
        raise CampaignError(f"--format: unknown format {fmt!r} (known: {', '.join(FORMATS)})")
    if fmt == "minari":
        try:
            import minari  # noqa: F401
        except ImportError:
            raise CampaignError("--format: 'minari' needs Minari: pip install 'pushlab[minari]'") from None


def _check_out(out: Path, resume: bool) -> Path:
    """The work folder of ``out``; refuses an existing non-empty ``out``."""
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise CampaignError(f"--out: {str(out)!r} exists and is not empty")
    work = out.parent / f".{out.name}.partial"
    if work.exists() and not resume:
        raise CampaignError(f"--out: an unfinished build of {str(out)!r} is in {str(work)!r} "
                            "(use --resume to continue it)")
    return work


def _plan(recipe: Recipe, fmt: str, fps: int | None, out: Path, resume: bool) -> _Plan:
    _check_format(fmt)
    fps = recipe.fps if fps is None else fps
    for variant in recipe.campaign.variants:
        try:
            decimation(fps, variant)
        except ValueError as e:
            raise CampaignError(str(e)) from None
    work = _check_out(out, resume)
    feats, action_mode = dataset_features(recipe)
    return _Plan(recipe, fmt, fps, feats, action_mode, out, work)


def dataset_features(recipe: Recipe) -> tuple[list[Feature], str]:
    """A recipe's frame fields and its environment's action mode: ``offset`` where every
    strategy acts through the environment, else ``torque``."""
    env_acting = all(s in ENV_ACTING for s in recipe.campaign.strategies)
    model, _ = load(recipe.campaign.variants[0])
    return (features(recipe.fields, env_acting, model.nq, model.nv),
            "offset" if env_acting else "torque")


def _check_resume(plan: _Plan) -> None:
    """Write ``build.json``, or check it against the build being resumed."""
    saved = plan.work / "build.json"
    now = {"format": plan.fmt, "fps": plan.fps, "recipe": plan.recipe.to_dict()}
    if saved.is_file():
        before = json.loads(saved.read_text())
        changed = [k for k in now if before.get(k) != now[k]]
        if changed:
            raise CampaignError(f"--resume: {changed[0]} differs from {str(saved)!r} "
                                f"(was {before.get(changed[0])!r}, now {now[changed[0]]!r})")
    plan.work.mkdir(parents=True, exist_ok=True)
    saved.write_text(json.dumps(now, indent=2))


def build(recipe_path: str | Path, out: str | Path, fmt: str, fps: int | None = None,
          resume: bool = False, workers: int | None = None, show_progress: bool = True) -> DatasetResult:
    """Run a recipe into a dataset at ``out`` (module doc). Raises :class:`CampaignError`
    (one line naming the bad value) before anything is written."""
    check_engine("local", workers)
    plan = _plan(load_recipe(recipe_path), fmt, fps, Path(out), resume)
    _check_resume(plan)
    shards = plan.work / "episodes"
    shards.mkdir(exist_ok=True)
    sink = EpisodeSink(str(shards), plan.fps, tuple(plan.feats))
    campaign = plan.work / "campaign"
    run_campaign(plan.recipe.campaign, campaign, workers, resume=campaign.exists(),
                 show_progress=show_progress, sink=sink)
    return _assemble(plan, campaign, sink, workers, show_progress)


def export(campaign_dir: str | Path, out: str | Path, fmt: str, fps: int | None = None,
           workers: int | None = None, show_progress: bool = True) -> DatasetResult:
    """Export an existing campaign's trials into a dataset at ``out`` (module doc)."""
    check_engine("local", workers)
    campaign = Path(campaign_dir)
    for name in (JOURNAL, "campaign.yaml", "trials.parquet"):
        if not (campaign / name).is_file():
            raise CampaignError(f"CAMPAIGN_DIR: {str(campaign)!r} has no {name} (not a finished campaign)")
    recipe = recipe_of_campaign(load_config(campaign / "campaign.yaml"), fps or 50)
    plan = _plan(recipe, fmt, fps, Path(out), resume=False)
    plan.work.mkdir(parents=True)
    sink = EpisodeSink(str(plan.work / "episodes"), plan.fps, tuple(plan.feats))
    Path(sink.directory).mkdir()
    if (campaign / "episodes").is_dir():
        for path in (campaign / "episodes").glob("*.parquet"):
            shutil.copy2(path, Path(sink.directory) / path.name)
    shutil.copytree(campaign, plan.work / "campaign", ignore=shutil.ignore_patterns("episodes", "logs"))
    return _assemble(plan, plan.work / "campaign", sink, workers, show_progress)


def _progress(show: bool) -> Progress:
    return Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                    TimeRemainingColumn(), console=Console(stderr=True), disable=not show)


def _fill_missing(specs: list[TrialSpec], sink: EpisodeSink, workers: int | None, show: bool) -> None:
    """Re-simulate the trials that have no shard (deterministic: the same frames)."""
    todo = [s for s in specs if not shard_path(Path(sink.directory), s.trial_id).is_file()]
    if not todo:
        return
    executor = make_executor("local", workers)
    try:
        with _progress(show) as bar:
            task = bar.add_task("re-simulating trials", total=len(todo))
            map_in_order(executor, _resimulate, [(s, sink) for s in todo],
                         lambda _: bar.advance(task))
    finally:
        executor.shutdown(wait=True, cancel_futures=True)


def _writer(plan: _Plan, root: Path) -> object:
    if plan.fmt == "lerobot":
        from pushlab.dataset.lerobot import LeRobotWriter

        return LeRobotWriter(root, plan.fps, plan.feats, plan.recipe.task)
    from pushlab.dataset.minari_export import MinariWriter, env_spec

    c = plan.recipe.campaign
    spec = env_spec(c.variants[0], plan.fps, c.duration_s, c.settle_s, plan.action_mode)
    return MinariWriter(root, plan.dataset_id, plan.feats, spec, plan.recipe.description)


def _assemble(plan: _Plan, campaign: Path, sink: EpisodeSink, workers: int | None,
              show: bool) -> DatasetResult:
    """Stream the campaign's episodes (trials.parquet order) into the dataset, write the
    card and rename the work folder's dataset to the output."""
    trials = pd.read_parquet(campaign / "trials.parquet", columns=["trial_id", "failure_reason"])
    ids = [t for t, why in zip(trials["trial_id"], trials["failure_reason"], strict=True) if why != "error"]
    store = Store(campaign / JOURNAL)
    try:
        specs = store.specs(ids)
    finally:
        store.close()
    _fill_missing(specs, sink, workers, show)
    root = plan.work / "dataset"
    if root.exists():
        shutil.rmtree(root)
    writer = _writer(plan, root)
    outcomes: list[tuple[str, bool]] = []
    with _progress(show) as bar:
        task = bar.add_task(f"writing {plan.fmt} episodes", total=len(ids))
        for trial_id in ids:
            shard = read_shard(shard_path(Path(sink.directory), trial_id))
            writer.add(shard)
            outcomes.append((shard.meta["record"]["strategy"], bool(shard.meta["record"]["recovered"])))
            bar.advance(task)
    d = decimation(plan.fps, plan.recipe.campaign.variants[0])
    summary = {"format": plan.fmt, "dataset_id": plan.dataset_id, "episodes": writer.episodes,
               "frames": writer.frames, "fps": plan.fps, "decimation": d,
               "action_mode": plan.action_mode, "recipe": plan.recipe.to_dict(),
               "recovered": sum(ok for _, ok in outcomes), "errors": len(trials) - len(ids),
               "features": [{"name": f.name, "dtype": f.dtype, "shape": list(f.shape), "unit": f.unit,
                             "description": f.description} for f in plan.feats]}
    writer.close(summary)
    (root / "README.md").write_text(dataset_card(plan.fmt, plan.dataset_id, plan.recipe.to_dict(),
                                                 plan.fps, d, plan.feats, outcomes, writer.frames,
                                                 plan.action_mode))
    (root / INFO_FILE).write_text(json.dumps(summary, indent=2))
    shutil.move(campaign, root / "campaign")
    plan.out.parent.mkdir(parents=True, exist_ok=True)
    plan.work.joinpath("dataset").replace(plan.out)
    shutil.rmtree(plan.work)
    return DatasetResult(plan.fmt, str(plan.out), plan.dataset_id, writer.episodes, writer.frames, plan.fps)


def info(path: str | Path) -> dict:
    """What a dataset folder holds: the export summary, with the totals re-read from the
    format's own files (LeRobot ``meta/info.json``, Minari ``metadata.json``)."""
    root = Path(path)
    summary_path = root / INFO_FILE
    if not summary_path.is_file():
        raise CampaignError(f"DIR: {str(root)!r} is not a pushlab dataset (no {INFO_FILE})")
    summary = json.loads(summary_path.read_text())
    read: Callable[[], tuple[int, int]]
    if summary["format"] == "lerobot":
        def read() -> tuple[int, int]:
            meta = json.loads((root / "meta" / "info.json").read_text())
            return meta["total_episodes"], meta["total_frames"]
    else:
        def read() -> tuple[int, int]:
            meta = json.loads((root / summary["dataset_id"] / "data" / "metadata.json").read_text())
            return meta["total_episodes"], meta["total_steps"]
    summary["episodes"], summary["frames"] = read()
    summary["path"] = str(root)
    return summary
