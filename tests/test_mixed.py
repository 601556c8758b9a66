"""Strategy domains (paper V, Fig. 3) and the mixed controller that picks from them."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from pushlab.control.domains import DomainPoint, Domains, mirrored
from pushlab.sim.push import PushSpec
from pushlab.trials.run import run_trial
from pushlab.trials.spec import TrialSpec

DIRS = (0.0, -45.0, -90.0, -135.0, 180.0)


def _domains(radius_n: dict[str, float]) -> Domains:
    """Round domains: each strategy's max push is ``radius_n`` in every direction."""
    points = {}
    for name, r in radius_n.items():
        pts = []
        for d in DIRS:
            a = math.radians(d)
            f = (r * math.cos(a), r * math.sin(a))
            pts.append(DomainPoint(d, r * 0.2, f, (f[0] * 0.2 / 75, f[1] * 0.2 / 75)))
        points[name] = pts
    return Domains("nominal", 0.2, points)


def test_hulls_are_mirror_symmetric_and_nested() -> None:
    dom = _domains({"hip": 100.0, "single-step": 200.0, "double-step": 300.0})
    for name in dom.points:
        hull = dom.hull(name)
        assert {tuple(np.round(p, 6)) for p in hull} == {tuple(np.round(p * [1, -1], 6)) for p in hull}
    assert len(mirrored(dom.points["hip"])) == 8


@pytest.mark.parametrize(("force", "expected"), [
    ((50.0, 0.0), "hip"), ((0.0, -150.0), "single-step"), ((-250.0, 0.0), "double-step"),
    ((0.0, 900.0), "double-step")])
def test_the_lowest_strategy_whose_domain_holds_the_push_is_picked(force, expected) -> None:
    dom = _domains({"hip": 100.0, "single-step": 200.0, "double-step": 300.0})
    assert dom.pick(np.array(force), "force") == expected
    assert dom.pick(np.array(force) * 0.2 / 75, "velocity") == expected


def _with_crossover(dom: Domains) -> Domains:
    """``dom`` with a crossover domain: the double step's, with a sideways point at 400 N."""
    dom.points["crossover"] = [p if p.direction_deg != -90.0 else
                               DomainPoint(-90.0, 80.0, (0.0, -400.0), (0.0, -400.0 * 0.2 / 75))
                               for p in dom.points["double-step"]]
    return dom


def test_a_push_beyond_every_hull_goes_to_the_double_step() -> None:
    """Also sideways, where the crossover's hull (the double step's with a farther sideways
    point) reaches further: the crossover recovers nothing beyond its own reach."""
    dom = _with_crossover(_domains({"hip": 100.0, "single-step": 200.0, "double-step": 300.0}))
    assert dom.pick(np.array([0.0, -380.0]), "force", margin=0.95) == "crossover"
    for force in ((0.0, -500.0), (0.0, 450.0), (600.0, 0.0), (-600.0, 0.0)):
        assert dom.pick(np.array(force), "force", margin=0.95) == "double-step"


@pytest.mark.parametrize(("heading_deg", "radius_n", "expected"), [(-55.0, 292.0, "double-step"),
                                                                 (-80.0, 320.0, "crossover")])
def test_a_strategy_is_a_candidate_only_where_it_reaches_further(heading_deg, radius_n, expected) -> None:
    """The crossover's hull (the double step's with a farther sideways point) runs outside
    the double step's between -45° and -90°. Both pushes lie between the two hulls' edges;
    the one whose nearest sampled direction is -45°, where the crossover adds nothing,
    does not go to the crossover, the one nearest -90° does."""
    dom = _with_crossover(_domains({"hip": 100.0, "single-step": 200.0, "double-step": 300.0}))
    a = math.radians(heading_deg)
    force = radius_n * np.array([math.cos(a), math.sin(a)])
    assert dom.pick(force, "force") == expected
    assert dom.pick(force * 0.2 / 75, "velocity") == expected
    assert dom.reaches_further("crossover", "double-step", force, "force") == (expected == "crossover")


def test_a_push_outside_every_margin_goes_to_the_lowest_hull_that_holds_it() -> None:
    """Sideways on this model the single step recovers nothing beyond the hip's max, so
    both domains end at the same point; a push between 95 % and 100 % of it goes to hip."""
    dom = _domains({"hip": 100.0, "single-step": 100.0})
    assert dom.pick(np.array([0.0, -98.0]), "force", margin=0.95) == "hip"
    assert dom.pick(np.array([0.0, -102.0]), "force", margin=0.95) == "single-step"
    wider = _domains({"hip": 100.0, "single-step": 200.0})
    assert wider.pick(np.array([0.0, -98.0]), "force", margin=0.95) == "single-step"


def test_mixed_runs_the_picked_strategy_exactly(tmp_path: Path) -> None:
    """With every push inside the in-place domain, mixed is the hip strategy bit for bit."""
    path = _domains({"hip": 1000.0}).save(tmp_path / "d.json")
    push = PushSpec(-90.0, 60.0, 0.2)
    mixed = run_trial(TrialSpec("mixed", push, options={"domains": str(path)}))
    hip = run_trial(TrialSpec("hip", push))
    assert mixed.record["recovered"] and hip.record["recovered"]
    assert np.array_equal(mixed.episode.qpos, hip.episode.qpos)
    picks = [e for e in mixed.episode.events if e[1] == "strategy_pick"]
    assert picks and picks[0][2]["strategy"] == "hip"
    assert mixed.record["picked_strategy"] == "hip" and hip.record["picked_strategy"] is None


def test_oracle_mode_picks_by_the_push_force(tmp_path: Path) -> None:
    path = _domains({"hip": 100.0, "single-step": 2000.0}).save(tmp_path / "d.json")
    push = PushSpec(0.0, 150.0, 0.2)
    oracle = run_trial(TrialSpec("mixed-oracle", push, options={"domains": str(path), "margin": 1.0}))
    picks = [e[2]["strategy"] for e in oracle.episode.events if e[1] == "strategy_pick"]
    assert picks == ["single-step"] and oracle.record["picked_strategy"] == "single-step"


def test_domains_round_trip_and_plot(tmp_path: Path) -> None:
    from pushlab.search.domains_plot import plot_domains

    dom = _domains({"hip": 100.0, "single-step": 200.0})
    again = Domains.load(dom.save(tmp_path / "d.json"))
    assert again.points == dom.points
    png = plot_domains(again, tmp_path / "fig3.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_table1_config_errors_name_the_key(tmp_path: Path, run_cli) -> None:
    path = tmp_path / "t1.yaml"
    path.write_text("strategy: mixed\ndirections: {forward: 0}\n")
    code, stderr = run_cli("table1", "--config", str(path))
    assert code == 2 and "unknown key 'directions'" in stderr
