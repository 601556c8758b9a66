"""Verification maps and iterative refinement (paper V, Fig. 4): the domain a map covers,
the failure regions' centroids, and a refinement round that repairs a failing push."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from pushlab.control.domains import DomainPoint, Domains
from pushlab.control.tables import ControlSample, ControlTable
from pushlab.engine.executor import make_executor
from pushlab.search.refine import (
    domain_mask,
    failure_centroids,
    force_push,
    load_refine_config,
    refine,
)
from pushlab.search.steps import SearchConfigError


def _ring(impulse_kgms: float) -> list[DomainPoint]:
    """A strategy reaching ``impulse_kgms`` in the five paper directions (0.2 s pushes)."""
    out = []
    for d in (0.0, -45.0, -90.0, -135.0, 180.0):
        f, a = impulse_kgms / 0.2, math.radians(d)
        out.append(DomainPoint(d, impulse_kgms, (f * math.cos(a), f * math.sin(a)), (0.0, 0.0)))
    return out


DOMAINS = Domains("nominal", 0.2, {"hip": _ring(20.0), "single-step": _ring(40.0)})
"""H(hip): 100 N all round; H(single-step): 200 N; Ω(single-step) is the ring between."""


def test_the_domain_is_the_hull_less_the_lower_strategy_hull() -> None:
    points = np.array([[50.0, 0.0], [150.0, 0.0], [0.0, -150.0], [250.0, 0.0], [-150.0, 0.0]])
    assert domain_mask(DOMAINS, "single-step", points).tolist() == [False, True, True, False, True]
    assert domain_mask(DOMAINS, "hip", points).tolist() == [True, False, False, False, False]


def test_failure_centroids_are_the_mean_of_each_connected_failure_region() -> None:
    fx, fy = (0.0, 50.0, 100.0, 150.0), (-100.0, -50.0, 0.0)
    in_domain = np.ones((4, 3), dtype=bool)
    in_domain[0, :] = False  # a failure outside the domain does not count
    recovered = np.ones((4, 3), dtype=bool)
    recovered[0, 2] = False
    recovered[2, 0] = recovered[3, 1] = False  # diagonal neighbours: one 8-connected region
    recovered[1, 2] = False  # a second region
    assert failure_centroids(fx, fy, in_domain, recovered) == [(125.0, -75.0), (50.0, 0.0)]
    assert failure_centroids(fx, fy, in_domain, np.ones((4, 3), dtype=bool)) == []


def test_a_push_the_table_already_has_is_not_searched_again(tmp_path: Path) -> None:
    from pushlab.engine.executor import InlineExecutor
    from pushlab.search.refine import RefineConfig, RoundResult, _add_samples

    sample = ControlSample(0.0, 30.0, (0.42, 0.0), (0.3, 0.25), 0.2, 3)
    table = ControlTable("single-step", "nominal", [sample])
    result = RoundResult(1, "t.json", [(150.0, 0.0)], [False], centroids_n=[(150.0, 0.0)])
    config = RefineConfig("single-step", "t.json", "d.json")
    refined = _add_samples(table, result, config, InlineExecutor(), None)
    assert refined.samples == table.samples
    assert result.added[0]["found"] is False and "already" in result.added[0]["skipped"]


def test_force_push_is_direction_and_impulse() -> None:
    direction, impulse = force_push((100.0, -100.0), 0.2)
    assert direction == pytest.approx(-45.0) and impulse == pytest.approx(0.2 * math.hypot(100, 100))
    assert force_push((-50.0, 0.0), 0.2) == pytest.approx((180.0, 10.0))


@pytest.mark.parametrize(("text", "key"), [
    ("strategy: single-step\ntable: t\ndomains: d\nfx_n: {start: 0, stop: 1, step: 1}\n"
     "fy_n: {start: 0, stop: 1, step: 1}\ncolour: red\n", "colour"),
    ("strategy: hip\ntable: t\ndomains: d\nfx_n: {start: 0, stop: 1, step: 1}\n"
     "fy_n: {start: 0, stop: 1, step: 1}\n", "strategy"),
    ("strategy: crossover\ntable: t\ndomains: d\nfx_n: {start: 0, stop: 1, step: 1}\n"
     "fy_n: {start: 0, stop: 1, step: 1}\n", "strategy"),
    ("strategy: single-step\ntable: t\ndomains: d\nfx_n: {start: 0, stop: 1, step: -50}\n"
     "fy_n: {start: 0, stop: 1, step: 1}\n", "fx_n"),
    ("strategy: single-step\ntable: t\ndomains: d\nfx_n: {start: 0, stop: 1, step: 1}\n"
     "fy_n: {start: 0, stop: 1, step: 1}\nrounds: 0\n", "rounds"),
    ("strategy: single-step\ntable: t\ndomains: d\nfx_n: {start: 0, stop: 1, step: 1}\n"
     "fy_n: {start: 0, stop: 1, step: 1}\nmaxpush_directions_deg: [0, .nan]\n", "maxpush_directions_deg"),
    ("strategy: single-step\ntable: t\ndomains: d\nfx_n: {start: 0, stop: 1, step: 1}\n"
     "fy_n: {start: 0, stop: 1, step: 1}\nmaxpush_directions_deg: forward\n", "maxpush_directions_deg"),
])
def test_bad_refine_configs_name_the_key(tmp_path: Path, text: str, key: str) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(SearchConfigError, match=key):
        load_refine_config(path)


def test_refine_cli_rejects_a_bad_config_and_writes_nothing(tmp_path: Path, run_cli) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text("strategy: single-step\ntable: t\ndomains: d\nfx_n: {start: 0, stop: 1, step: 1}\n"
                    "fy_n: {start: 0, stop: 1, step: 1}\nrounds: -1\n")
    out = tmp_path / "out"
    code, stderr = run_cli("refine", str(path), "--out", str(out))
    assert code == 2 and not out.exists() and "rounds" in stderr


def _maxpush_row(direction_deg: float, before: tuple[float, float], after: tuple[float, float]) -> dict:
    def result(m: tuple[float, float]) -> dict:
        return {"max_impulse_kgms": m[0], "robust_max_impulse_kgms": m[1]}
    return {"direction_deg": direction_deg, "floor_kgms": 20.0, "before": result(before),
            "after": result(after)}


def test_the_report_names_the_directions_whose_max_push_the_refinement_lowered() -> None:
    from pushlab.search.refine import RefineConfig, RoundResult, report

    config = RefineConfig("single-step", "t.json", "d.json", fx_n=(0.0,), fy_n=(0.0,))
    rounds = [RoundResult(0, "out/table_round_0.json", [(150.0, 0.0)], [True])]
    fell = report(config, rounds, [_maxpush_row(0.0, (50.0, 45.0), (52.0, 50.0)),
                                   _maxpush_row(180.0, (34.0, 34.0), (32.3, 32.3))])
    assert "| 180 | 20.00 | 34.00 (34.00) | 32.30 (32.30) |" in fell
    lowered = fell.split("Lower after the refinement")[1]
    assert "180° 34.00 (34.00) -> 32.30 (32.30)" in lowered and lowered.count("°") == 1
    same = report(config, rounds, [_maxpush_row(0.0, (50.0, 45.0), (50.0, 45.0))])
    assert "No direction's max push is lower" in same and "Lower after" not in same
    assert "Max push before and after" not in report(config, rounds)


def test_the_refinement_keeps_the_round_with_the_fewest_failures() -> None:
    """A round whose samples fail more grid points than they repair is not kept; of
    equal rounds the earliest (the fewer samples) is."""
    from pushlab.search.refine import RefineConfig, RoundResult, kept_round, report

    def round_(k: int, recovered: list[bool]) -> RoundResult:
        return RoundResult(k, f"out/table_round_{k}.json", [(50.0 * i, 0.0) for i in range(4)],
                           recovered)

    worse = [round_(0, [True, False, False, True]), round_(1, [True, True, False, True]),
             round_(2, [False, True, False, False])]
    assert kept_round(worse).round == 1
    text = report(RefineConfig("single-step", "t.json", "d.json", fx_n=(0.0,), fy_n=(0.0,)), worse)
    assert "table.json is table_round_1.json" in text
    assert "1 of 4 domain points still fail with table_round_1.json" in text
    assert "- (+100, +0) N" in text.split("What remains")[1]
    equal = [round_(0, [True, False, True, True]), round_(1, [False, True, True, True])]
    assert kept_round(equal).round == 0


def test_a_refinement_round_repairs_the_failing_push_at_its_centroid(tmp_path: Path) -> None:
    """The table's only sample (for a 40 kg m/s push) steps too far inward for a forward
    30 kg m/s push (150 N, inside Ω(single-step)): it fails; the search around it finds
    controls that recover it, and the refitted table, whose spline passes through the new
    sample, recovers it in the next verification."""
    bad = ControlSample(0.0, 40.0, (0.570151, 0.0), (0.3, -0.2), 0.1, 1)
    ControlTable("single-step", "nominal", [bad]).save(tmp_path / "table.json")
    DOMAINS.save(tmp_path / "domains.json")
    config = tmp_path / "refine.yaml"
    config.write_text(f"strategy: single-step\ntable: {tmp_path / 'table.json'}\n"
                      f"domains: {tmp_path / 'domains.json'}\n"
                      "fx_n: {start: 150, stop: 150, step: 50}\nfy_n: {start: 0, stop: 0, step: 50}\n"
                      "window_rad: [0.1, 0.45]\nwindow_cells: [3, 3]\nsearch_refine_rounds: 0\n"
                      "rounds: 2\nmaxpush_directions_deg: [0]\n")
    out = tmp_path / "out"
    with make_executor("local", 2) as pool:
        rounds = refine(load_refine_config(config), out, pool)
    assert [r.recovered for r in rounds] == [[False], [True]]
    assert rounds[0].centroids_n == [(150.0, 0.0)]
    assert rounds[0].added[0]["found"]
    final = ControlTable.load(out / "table.json")
    assert len(final.samples) == 2
    new = final.samples[1]
    assert final.lookup(np.array(new.com_vel_mps)) == pytest.approx(new.controls_rad)
    saved = json.loads((out / "rounds.json").read_text())
    assert [r["failures"] for r in saved] == [1, 0]
    assert {p.name for p in out.glob("round_*.png")} == {"round_0.png", "round_1.png"}
    assert "Every grid point of the domain recovers" in (out / "report.md").read_text()
    assert "table.json is table_round_1.json" in (out / "report.md").read_text()
    # the max-push check, above H(hip)'s 20 kg m/s: 30 kg m/s lies on its 5 kg m/s grid
    # and failed with the starting table, so that table's robust max is below it
    (check,) = json.loads((out / "maxpush.json").read_text())
    assert check["direction_deg"] == 0.0 and check["floor_kgms"] == 20.0
    assert check["before"]["robust_max_impulse_kgms"] < 30.0
    assert "| 0 | 20.00 |" in (out / "report.md").read_text()
