"""The dataset card (``README.md`` in every export): what is in it, how it was made, how to
load it. Every number in it is counted from the episodes written."""

from __future__ import annotations

from collections import Counter

import yaml

import pushlab
from pushlab.dataset.frames import Feature


def _fields_table(feats: list[Feature]) -> list[str]:
    rows = ["| field | dtype | shape | unit | meaning |", "| --- | --- | --- | --- | --- |"]
    rows += [f"| `{f.name}` | {f.dtype} | {list(f.shape)} | {f.unit} | {f.description} |" for f in feats]
    return rows


def _loading(fmt: str, dataset_id: str) -> list[str]:
    if fmt == "lerobot":
        return ["```python", "from lerobot.datasets.lerobot_dataset import LeRobotDataset",
                f'ds = LeRobotDataset("{dataset_id}", root="THIS_FOLDER")',
                'frame = ds[0]  # frame["observation.state"], frame["action"], ...', "```"]
    return ["```python", 'import os; os.environ["MINARI_DATASETS_PATH"] = "THIS_FOLDER"',
            "import minari, pushlab.rl  # pushlab.rl registers pushlab/PushRecovery-v0",
            f'ds = minari.load_dataset("{dataset_id}"); env = ds.recover_environment()', "```"]


def dataset_card(fmt: str, dataset_id: str, recipe: dict, fps: int, decimation: int,
                 feats: list[Feature], outcomes: list[tuple[str, bool]], frames: int,
                 action_mode: str) -> str:
    """The card's Markdown; ``outcomes`` is (strategy, recovered) per episode."""
    episodes = Counter(s for s, _ in outcomes)
    recovered = Counter(s for s, ok in outcomes if ok)
    lines = [f"# {dataset_id}", "", recipe.get("description") or "A pushlab push-recovery dataset.", "",
             f"- format: {'LeRobotDataset v3.0' if fmt == 'lerobot' else 'Minari (Arrow storage)'}",
             f"- episodes: {len(outcomes)}, frames: {frames}",
             f"- frame rate: {fps} Hz (every {decimation}th physics step of {fps * decimation} Hz)",
             f"- environment action: {action_mode} (`pushlab/PushRecovery-v0`, action_mode={action_mode!r})",
             f"- pushlab version: {pushlab.__version__}",
             f"- licence: {recipe.get('license', 'MIT')}", "", "## Success rate per strategy", "",
             "| strategy | episodes | recovered | rate |", "| --- | --- | --- | --- |"]
    lines += [f"| {s} | {n} | {recovered[s]} | {recovered[s] / n:.3f} |" for s, n in sorted(episodes.items())]
    lines += ["", "## Fields", "", *_fields_table(feats), "",
              "A frame is the transition between two recorded states `d` physics steps apart: its",
              "observation, action and privileged keys are read at the first, `next.*` after the",
              "second. An episode ends at the transition of a fall (`next.terminated`) or at the",
              "time limit (`next.truncated`). `observation.state` is the learning environment's",
              "observation (never the push); the reward is its reward function.", "",
              "## Loading", "", *_loading(fmt, dataset_id), "", "## Recipe", "", "```yaml",
              yaml.safe_dump(recipe, sort_keys=False).rstrip(), "```", "",
              "Made by pushlab (`pushlab dataset build` or `export`); the campaign, its journal and",
              "trials.parquet are in `campaign/`. Trials are deterministic: `pushlab dataset export",
              "campaign --out DIR` rebuilds the frames from the journalled specs.", ""]
    return "\n".join(lines)
