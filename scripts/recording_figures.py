"""Screenshots of a stepping trial's default rerun view, and the Foxglove layout, for the docs.

Runs the single step on a 300 N forward push, writes its ``.rrd``, opens it in rerun's own
viewer started headless, and saves the whole viewer at three moments (the push, the
touchdown, standing again) as small palette PNGs in docs/figures/recording_*.png; then
writes docs/foxglove-layout.json. The headless viewer needs a Vulkan driver: on Debian,
``apt-get install -y mesa-vulkan-drivers`` (software rendering, no GPU needed).

    python scripts/recording_figures.py [--out docs]
"""

from __future__ import annotations

import argparse
import io
import socket
import sys
import tempfile
import time
from pathlib import Path

from PIL import Image
from rerun.experimental import ViewerClient

from pushlab.log.foxglove_layout import write_layout
from pushlab.log.rerun_log import TIMELINE, write_rrd
from pushlab.sim.push import PushSpec
from pushlab.trials.run import TrialResult, run_trial
from pushlab.trials.spec import TrialSpec

SPEC = TrialSpec("single-step", PushSpec(direction_deg=0, force_n=300.0))
WIDTH_PX = 1280
"""Width of the saved screenshots (the headless viewer renders 1920 x 1080)."""
COLORS = 256
"""Palette size of the saved PNGs."""
LOAD_S = 4.0
"""Time the viewer gets to load the recording before the first screenshot."""


def moments(result: TrialResult) -> dict[str, float]:
    """Name -> simulation time [s]: mid-push, just after the first touchdown, 1 s after it."""
    push = result.spec.push
    touchdown_s = result.outcome.touchdowns[0].time_s
    return {"push": push.start_s + 0.5 * push.duration_s, "touchdown": touchdown_s + 0.05,
            "after": touchdown_s + 1.0}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _small_png(png: bytes) -> bytes:
    img = Image.open(io.BytesIO(png)).convert("RGB")
    img = img.resize((WIDTH_PX, round(img.height * WIDTH_PX / img.width)), Image.LANCZOS)
    out = io.BytesIO()
    img.quantize(colors=COLORS, method=Image.Quantize.MEDIANCUT).save(out, "PNG", optimize=True)
    return out.getvalue()


def screenshots(rrd: Path, times_s: dict[str, float], figures: Path) -> list[Path]:
    """Save the viewer at each of ``times_s`` as figures/recording_<name>.png."""
    viewer = ViewerClient.spawn(headless=True, port=_free_port(), hide_welcome_screen=True,
                                executable_path=str(Path(sys.executable).with_name("rerun")))
    paths = []
    try:
        viewer.open(str(rrd.resolve()))
        time.sleep(LOAD_S)
        for name, t_s in times_s.items():
            viewer.set_time(TIMELINE, duration=t_s, play_state="paused")
            viewer.take_screenshot()  # the first paint after a seek can show the old time
            time.sleep(0.5)
            path = figures / f"recording_{name}.png"
            path.write_bytes(_small_png(viewer.take_screenshot()))
            paths.append(path)
    finally:
        viewer.quit()
    return paths


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("docs"), help="docs folder")
    args = parser.parse_args()
    figures = args.out / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    result = run_trial(SPEC)
    with tempfile.TemporaryDirectory() as tmp:
        rrd = write_rrd(Path(tmp) / "single_step.rrd", result)
        for path in screenshots(rrd, moments(result), figures):
            print(f"{path} ({path.stat().st_size // 1024} KiB)", file=sys.stderr)
    print(write_layout(args.out / "foxglove-layout.json"), file=sys.stderr)


if __name__ == "__main__":
    main()
