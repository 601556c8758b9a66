"""What a dataset costs, as a ratio in one run: a recipe built as a dataset against the same
campaign run without it (``pushlab dataset bench``).

Both run in this process (one worker, so that the process's CPU time holds all the work),
alternately (the campaign first in odd repeats, the build first in even ones), into
temporary folders; the best of ``repeats`` runs of each counts. CPU time
is the measure (wall time is reported too): on a shared machine the wall time of the same
trial varies by more than the export costs. The model variants are loaded and settled
first so that neither run pays for the caches of this process.

The whole-run ratio can come out below 1 when the machine's load drifts more than the
export costs, so the frames' own share is measured as well, interleaved per trial: the
first ``trials`` trials of the recipe are simulated and then turned into a shard, each
timed (``frames_share``: the extraction's CPU time over the simulation's).
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from pushlab.campaign.plan import make_plan
from pushlab.campaign.run import run_campaign
from pushlab.dataset.build import EpisodeSink, build, dataset_features
from pushlab.dataset.recipe import load_recipe
from pushlab.trials.run import run_trial, settled_state


def _timed(run: object) -> tuple[float, float, object]:
    """(CPU seconds of this process, wall seconds, result) of ``run()``."""
    c0, w0 = time.process_time(), time.perf_counter()
    result = run()  # type: ignore[operator]
    return time.process_time() - c0, time.perf_counter() - w0, result


def frames_share(recipe_path: str | Path, trials: int) -> float:
    """CPU time of turning trials into shards over the CPU time of simulating them."""
    recipe = load_recipe(recipe_path)
    specs = [t.spec for t in make_plan(recipe.campaign).trials[:trials]]
    feats, _ = dataset_features(recipe)
    sim_s = frames_s = 0.0
    with tempfile.TemporaryDirectory(prefix="pushlab-cost-") as tmp:
        sink = EpisodeSink(tmp, recipe.fps, tuple(feats))
        for spec in specs:
            c_sim, _, result = _timed(lambda spec=spec: run_trial(spec))
            c_frames, _, _ = _timed(lambda result=result: sink(result))
            sim_s, frames_s = sim_s + c_sim, frames_s + c_frames
    return frames_s / sim_s


def export_cost(recipe_path: str | Path, fmt: str = "lerobot", repeats: int = 1, trials: int = 5) -> dict:
    """CPU and wall seconds of the campaign alone and of the dataset build, their ratio, and
    the frames' share of a trial's CPU time (module doc)."""
    recipe = load_recipe(recipe_path)
    for variant in recipe.campaign.variants:
        settled_state(variant)
    campaign, dataset = [], []
    result = None
    for r in range(repeats):
        with tempfile.TemporaryDirectory(prefix="pushlab-cost-") as tmp:
            def alone(tmp: str = tmp) -> None:
                campaign.append(_timed(lambda: run_campaign(
                    recipe.campaign, Path(tmp) / "campaign", 1, show_progress=False))[:2])

            def with_dataset(tmp: str = tmp) -> None:
                nonlocal result
                *times, result = _timed(lambda: build(
                    recipe_path, Path(tmp) / "dataset", fmt, workers=1, show_progress=False))
                dataset.append(tuple(times))

            for run in (alone, with_dataset) if r % 2 == 0 else (with_dataset, alone):
                run()
    assert result is not None
    c_cpu, c_wall = min(c for c, _ in campaign), min(w for _, w in campaign)
    d_cpu, d_wall = min(c for c, _ in dataset), min(w for _, w in dataset)
    return {"recipe": str(recipe_path), "format": fmt, "episodes": result.episodes,
            "frames": result.frames, "campaign_cpu_s": round(c_cpu, 3), "build_cpu_s": round(d_cpu, 3),
            "ratio": round(d_cpu / c_cpu, 3), "campaign_wall_s": round(c_wall, 3),
            "build_wall_s": round(d_wall, 3), "wall_ratio": round(d_wall / c_wall, 3),
            "frames_share": round(frames_share(recipe_path, trials), 4), "frames_share_trials": trials}
