"""Max-push search (paper V, Fig. 3a): bracketing, bisection, robust max, islands, parallel."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from pushlab.model.builder import load
from pushlab.search.maxpush import SearchResult, max_impulse, maxpush
from pushlab.sim.index import ModelIndex


def _counted(pred: Callable[[float], bool]) -> tuple[Callable[[float], bool], list[float]]:
    calls: list[float] = []

    def recovers(impulse_kgms: float) -> bool:
        calls.append(impulse_kgms)
        return pred(impulse_kgms)

    return recovers, calls


def _check_bookkeeping(res: SearchResult, calls: list[float]) -> None:
    assert len(calls) == len(set(calls)) == res.trials == len(res.evaluations)
    assert [i for i, _ in res.evaluations] == sorted(calls)


def test_monotone_threshold_within_tol() -> None:
    recovers, calls = _counted(lambda i: i <= 37.3)
    res = max_impulse(recovers, start_kgms=10.0, tol_kgms=1.0, grid_kgms=5.0)
    assert 37.3 - 1.0 <= res.max_impulse_kgms <= 37.3
    assert res.robust_max_impulse_kgms == res.max_impulse_kgms
    assert res.islands_kgms == [] and not res.capped
    _check_bookkeeping(res, calls)
    assert all(ok == (i <= 37.3) for i, ok in res.evaluations)


def test_non_monotone_robust_max_and_islands() -> None:
    recovers, calls = _counted(lambda i: i <= 40.0 or 55.0 <= i <= 60.0)
    res = max_impulse(recovers, start_kgms=10.0, tol_kgms=1.0, grid_kgms=5.0)
    assert 40.0 - 5.0 <= res.robust_max_impulse_kgms <= 40.0
    assert len(res.islands_kgms) == 1
    lo, hi = res.islands_kgms[0]
    assert 55.0 <= lo <= hi <= 60.0 and hi - lo >= 5.0 - 1e-9
    _check_bookkeeping(res, calls)


def test_max_below_start_is_found() -> None:
    recovers, calls = _counted(lambda i: i <= 3.2)
    res = max_impulse(recovers, start_kgms=10.0, tol_kgms=1.0)
    assert 3.2 - 1.0 <= res.max_impulse_kgms <= 3.2
    assert res.robust_max_impulse_kgms == res.max_impulse_kgms
    _check_bookkeeping(res, calls)


def test_nothing_recovers_gives_zero() -> None:
    recovers, calls = _counted(lambda i: False)
    res = max_impulse(recovers, start_kgms=10.0, tol_kgms=1.0)
    assert res.max_impulse_kgms == res.robust_max_impulse_kgms == 0.0
    assert res.islands_kgms == []
    assert max(calls) == 10.0 and min(calls) <= 1.0
    _check_bookkeeping(res, calls)


def test_everything_recovers_is_capped_at_max() -> None:
    recovers, calls = _counted(lambda i: True)
    res = max_impulse(recovers, start_kgms=10.0, max_kgms=50.0, grid_kgms=5.0)
    assert res.capped and res.max_impulse_kgms == res.robust_max_impulse_kgms == 50.0
    assert max(calls) == 50.0
    _check_bookkeeping(res, calls)


def test_bad_arguments_are_rejected() -> None:
    with pytest.raises(ValueError, match="start_kgms"):
        max_impulse(lambda i: True, start_kgms=0.0)
    with pytest.raises(ValueError, match="tol_kgms"):
        max_impulse(lambda i: True, tol_kgms=0.0)


def test_maxpush_parallel_matches_serial() -> None:
    """Physics: forkserver workers give the same numbers as a serial run (Determinism)."""
    kw = {"tol_kgms": 4.0, "grid_kgms": 10.0}
    directions = [180.0, -135.0]
    serial = maxpush("stance", directions, workers=1, **kw)
    seen: list[float] = []
    parallel = maxpush("stance", directions, workers=2, progress=lambda r: seen.append(
        r["direction_deg"]), **kw)
    assert parallel == serial
    mass_kg = ModelIndex.of(load("nominal")[0]).total_mass_kg
    assert sorted(seen) == sorted(directions)
    for r, d in zip(serial, directions, strict=True):
        assert r["direction_deg"] == d and r["strategy"] == "stance"
        assert 0.0 < r["robust_max_impulse_kgms"] <= r["max_impulse_kgms"]
        assert r["failure_reason_above"] is not None
        assert r["max_impulse_per_mass_mps"] == pytest.approx(r["max_impulse_kgms"] / mass_kg,
                                                              abs=1e-6)
        assert r["com_vel_at_push_end_mps"][0] < 0  # both pushes point backward


def test_maxpush_cli_refuses_an_unknown_floor_strategy(run_cli) -> None:
    """``--above`` names a strategy to measure above; an unknown one exits 2 with one line
    naming it, before any trial runs."""
    code, stderr = run_cli("maxpush", "--strategy", "double-step", "--above", "no-such-strategy")
    assert code == 2
    assert "no-such-strategy" in stderr and len(stderr.strip().splitlines()) == 1
