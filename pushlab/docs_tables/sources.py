"""Where the generated tables read from: the shipped artefacts and the measurement
outputs committed under ``docs/results/``.

A results file is ``{"command", "measured", "commit", "inputs", "output"}``: the command that
produced ``output`` (its ``--json`` on stdout), the date, the commit it ran on, and the
SHA-256 of every artefact it depends on, so a result measured before an artefact changed
is known to be stale (:func:`stale_results`).
"""

from __future__ import annotations

import datetime
import hashlib
import json
import subprocess
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

RESULTS_DIR = "docs/results"
STEP_TABLES = ("policies/single-step.json", "policies/double-step.json")
MIXED_INPUTS = ("policies/domains.json", *STEP_TABLES)
PPO_INPUTS = ("policies/ppo/policy.json", "policies/ppo/policy.safetensors")
PHYSICS = ("pushlab/model/params.py", "pushlab/model/builder.py", "pushlab/sim/loop.py",
           "pushlab/sim/servo.py")
"""The model and the trial loop: every measurement that runs trials depends on them."""


def _campaign_rows(out_dir: Path, columns: tuple[str, ...]) -> dict:
    """The listed columns of a campaign's trials (``trials.parquet``), in plan order."""
    import pandas as pd

    df = pd.read_parquet(out_dir / "trials.parquet")
    return {"trials": df[list(columns)].to_dict(orient="records")}


@dataclass(frozen=True)
class Measurement:
    """A command whose ``--json`` output a page's tables are made from. ``{out}`` in
    ``argv`` is a fresh folder (campaigns); ``rows`` adds columns of its trials."""

    argv: tuple[str, ...]
    inputs: tuple[str, ...] = ()
    rows: tuple[str, ...] = ()
    shown_out: str = ""

    def command(self) -> str:
        return " ".join(self.shown_out if a == "{out}" else a for a in ("pushlab", *self.argv))


CAMPAIGN_PATHS = ("out_dir", "parquet", "report", "plots", "logs")
"""Keys of a campaign's ``--json`` that name files in its (temporary) folder: not kept."""
CAMPAIGN_COLUMNS = ("model_variant", "direction_deg", "force_n", "impulse_kgms", "recovered",
                    "failure_reason", "steps_taken", "picked_strategy")

MEASUREMENTS: dict[str, Measurement] = {
    "table1": Measurement(("table1", "--workers", "2", "--json"),
                          ("configs/table1.yaml", *MIXED_INPUTS, *PHYSICS)),
    "compare": Measurement(("compare", "--workers", "2", "--json"), (*MIXED_INPUTS, *PPO_INPUTS, *PHYSICS)),
    "robustness": Measurement(("robustness", "--workers", "2", "--json"),
                              ("policies/single-step.json", *PHYSICS)),
    "verify_mixed": Measurement(
        ("campaign", "configs/verify_mixed.yaml", "--out", "{out}", "--workers", "2", "--json"),
        ("configs/verify_mixed.yaml", *MIXED_INPUTS, *PHYSICS), CAMPAIGN_COLUMNS, "out/verify"),
    "robustness_crossover": Measurement(
        ("campaign", "configs/robustness_crossover.yaml", "--out", "{out}", "--workers", "2", "--json"),
        ("configs/robustness_crossover.yaml", "configs/pcg/crossover_step.yaml", *PHYSICS), CAMPAIGN_COLUMNS,
        "out/robustness_crossover"),
    "control_rate_1khz": Measurement(
        ("maxpush", "--strategy", "mixed", "--directions", "0,-90,180", "--variant", "control-1khz",
         "--workers", "2", "--json"), (*MIXED_INPUTS, *PHYSICS)),
    "limits": Measurement(("limits", "--json"), PHYSICS),
    "sagittal_bound": Measurement(("sagittal-bound", "--json"), PHYSICS),
    "model": Measurement(("model", "--json"), PHYSICS[:2]),
    "bench": Measurement(("bench", "--all", "--json"), PHYSICS),
    "bench_env": Measurement(("bench", "--env", "--json"), PHYSICS),
    "dataset_cost": Measurement(("dataset", "bench", "datasets/mixed-demos-small.yaml", "--repeats", "2",
                                 "--trials", "5", "--json"), ("datasets/mixed-demos-small.yaml", *PHYSICS)),
}
"""The measurements behind the docs' tables, by results file name (``docs/results/NAME.json``)."""

CHEAP = ("limits", "model")
"""Measurements fast enough (about a second) for a test to repeat and compare."""


def file_digest(path: Path) -> str:
    """SHA-256 of a file's bytes; of a YAML file's parsed content, so a comment edit is no
    change of the config."""
    if not path.is_file():
        return "missing"
    if path.suffix in (".yaml", ".yml"):
        import yaml

        data = json.dumps(yaml.safe_load(path.read_text()), sort_keys=True).encode()
        return hashlib.sha256(data).hexdigest()
    return hashlib.sha256(path.read_bytes()).hexdigest()


@dataclass
class Sources:
    """The repository the pages are generated from (``root``), with parsed files cached."""

    root: Path
    _cache: dict[str, object] = field(default_factory=dict)

    def json(self, rel: str) -> object:
        if rel not in self._cache:
            self._cache[rel] = json.loads((self.root / rel).read_text())
        return self._cache[rel]

    def result(self, name: str) -> dict:
        """A results file (``docs/results/NAME.json``); its ``output`` is the command's JSON."""
        return self.json(f"{RESULTS_DIR}/{name}.json")  # type: ignore[return-value]

    def output(self, name: str):
        return self.result(name)["output"]


def run_measurement(name: str, root: Path, run: Callable[[list[str]], str] | None = None) -> dict:
    """Run measurement ``name`` in ``root`` and return its results record (not written)."""
    m = MEASUREMENTS[name]
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out"
        argv = [str(out) if a == "{out}" else a for a in m.argv]
        if run is None:
            proc = subprocess.run([sys.executable, "-m", "pushlab", *argv], cwd=root, check=True,
                                  stdout=subprocess.PIPE, text=True)
            text = proc.stdout
        else:
            text = run(argv)
        output = json.loads(text)
        if m.rows:
            kept = {k: v for k, v in output.items() if k not in CAMPAIGN_PATHS}
            output = kept | _campaign_rows(out, m.rows)
    return record(name, root, output)


def record(name: str, root: Path, output: object) -> dict:
    """The results record of measurement ``name`` whose command printed ``output``."""
    m = MEASUREMENTS[name]
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root, text=True,
                                capture_output=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        commit = "unknown"
    return {"command": m.command(), "measured": datetime.date.today().isoformat(), "commit": commit,
            "inputs": {rel: file_digest(root / rel) for rel in m.inputs}, "output": output}


def write_result(root: Path, name: str, rec: dict) -> Path:
    path = root / RESULTS_DIR / f"{name}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(rec, indent=1, ensure_ascii=False) + "\n")
    return path


def stale_results(root: Path) -> list[str]:
    """Results files measured on an artefact that has changed since, or whose command is
    not the one registered; each line names the file, the reason and the command to re-run."""
    out = []
    for name, m in MEASUREMENTS.items():
        path = root / RESULTS_DIR / f"{name}.json"
        if not path.is_file():
            out.append(f"{RESULTS_DIR}/{name}.json: missing (run `{m.command()}`)")
            continue
        rec = json.loads(path.read_text())
        if rec.get("command") != m.command():
            out.append(f"{RESULTS_DIR}/{name}.json: made with `{rec.get('command')}`, "
                       f"registered `{m.command()}`")
        for rel in m.inputs:
            if rec.get("inputs", {}).get(rel) != file_digest(root / rel):
                out.append(f"{RESULTS_DIR}/{name}.json: measured before {rel} changed "
                           f"(re-run `{m.command()}`)")
    return out
