"""Load a pushlab LeRobot export with the real ``lerobot`` (offline) and print what it holds:
length, episode count, dtypes and shapes, a ``delta_timestamps`` chunk, a DataLoader batch.
Run by ``make check-lerobot`` in its own Python 3.12 environment (.venv-lerobot):
``python datasets/check_lerobot.py DATASET_DIR``."""

import json
import os
import sys
from pathlib import Path

os.environ.setdefault("HF_HUB_OFFLINE", "1")

import lerobot
import torch
from lerobot.datasets.lerobot_dataset import LeRobotDataset

root = sys.argv[1]
repo_id = json.loads((Path(root) / "pushlab-dataset.json").read_text())["dataset_id"]
ds = LeRobotDataset(repo_id, root=root)
print(f"lerobot {lerobot.__version__}, torch {torch.__version__}: dataset {repo_id} at {root}: "
      f"{len(ds)} frames, {ds.num_episodes} episodes, {ds.fps} fps")
frame = ds[0]
for key, value in frame.items():
    if isinstance(value, torch.Tensor):
        print(f"  {key:30s} {value.dtype!s:15s} {tuple(value.shape)}")
    else:
        print(f"  {key:30s} {type(value).__name__}")
assert len(ds) == ds.meta.total_frames and ds.num_episodes == ds.meta.total_episodes
step = 1.0 / ds.fps
chunked = LeRobotDataset(repo_id, root=root, delta_timestamps={
    "action": [k * step for k in range(10)], "observation.state": [-step, 0.0]})
item = chunked[5]
print(f"delta_timestamps: action chunk {tuple(item['action'].shape)}, "
      f"observation.state pair {tuple(item['observation.state'].shape)}, "
      f"padded {item['action_is_pad'].sum().item()} of 10")
assert torch.equal(item["action"][0], ds[5]["action"])
loader = torch.utils.data.DataLoader(ds, batch_size=32, shuffle=True, num_workers=0)
batch = next(iter(loader))
print("DataLoader batch:", {k: tuple(v.shape) for k, v in batch.items() if isinstance(v, torch.Tensor)})
starts, ends = ds.meta.episodes["dataset_from_index"], ds.meta.episodes["dataset_to_index"]
print("episode lengths:", [int(b - a) for a, b in zip(starts, ends, strict=True)])
print("recovered per episode:", list(ds.meta.episodes["recovered"]))
