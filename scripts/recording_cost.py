"""What writing a trial's recordings costs, as a ratio to simulating the trial, in one run.

Simulates a trial, then writes its MCAP and its ``.rrd``, three times (after one warm-up
round that loads the model, the settled stance and the writers' imports), and prints each
round's CPU times and the median ratio (MCAP + rrd) / simulation as JSON on stdout.

    python scripts/recording_cost.py [--strategy single-step] [--force 300] [--direction 0]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

from pushlab.log.mcap_log import write_mcap
from pushlab.log.rerun_log import write_rrd
from pushlab.sim.push import PushSpec
from pushlab.trials.run import run_trial
from pushlab.trials.spec import TrialSpec

ROUNDS = 3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--strategy", default="single-step")
    parser.add_argument("--force", type=float, default=300.0, help="push force [N], 0.2 s")
    parser.add_argument("--direction", type=float, default=0.0, help="push direction [deg]")
    args = parser.parse_args()
    spec = TrialSpec(args.strategy, PushSpec(direction_deg=args.direction, force_n=args.force))
    rounds = []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(ROUNDS + 1):
            t0 = time.process_time()
            result = run_trial(spec)
            t1 = time.process_time()
            write_mcap(Path(tmp) / "t.mcap", result)
            t2 = time.process_time()
            write_rrd(Path(tmp) / "t.rrd", result)
            t3 = time.process_time()
            if k:
                rounds.append({"simulate_s": t1 - t0, "mcap_s": t2 - t1, "rrd_s": t3 - t2,
                               "ratio": (t3 - t1) / (t1 - t0)})
                print(f"round {k}: simulate {t1 - t0:.2f} s, MCAP {t2 - t1:.2f} s, "
                      f"rrd {t3 - t2:.2f} s", file=sys.stderr)
    print(json.dumps({"trial": f"{args.strategy} {args.force:g} N {args.direction:g} deg",
                      "simulated_s": round(float(result.episode.time_s[-1]), 3),
                      "rounds": rounds,
                      "median_ratio": statistics.median(r["ratio"] for r in rounds)}, indent=1))


if __name__ == "__main__":
    main()
