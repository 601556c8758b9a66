"""Step-control tables: the robust cell of a search grid and the thin-plate-spline surface."""

from __future__ import annotations

import numpy as np
import pytest

from pushlab.control.tables import ControlSample, ControlTable
from pushlab.search.steps import robust_cell


def test_robust_cell_is_deepest_in_the_largest_success_region() -> None:
    grid = np.zeros((9, 9), dtype=bool)
    grid[1:8, 2:7] = True
    grid[0, 8] = True
    (i, j), size = robust_cell(grid)
    assert size == 35 and (i, j) == (4, 4)
    assert robust_cell(np.zeros((3, 3), dtype=bool)) is None


def _table() -> ControlTable:
    rng = np.random.default_rng(0)
    samples = [ControlSample(0.0, 50.0, (float(vx), float(vy)), (float(s), float(lat)), 0.5, 10)
               for vx, vy, s, lat in zip(rng.uniform(-1, 1, 8), -rng.uniform(0, 1, 8),
                                         rng.uniform(-0.3, 0.3, 8), rng.uniform(-0.3, 0.3, 8),
                                         strict=True)]
    return ControlTable("single-step", "nominal", samples)


def test_the_spline_passes_through_its_samples() -> None:
    table = _table()
    for s in table.samples:
        assert table.lookup(np.array(s.com_vel_mps)) == pytest.approx(s.controls_rad, abs=1e-8)


def test_left_pushes_are_served_by_mirroring(tmp_path) -> None:
    table = _table()
    v = np.array([0.4, -0.3])
    assert table.lookup(v * [1, -1]) == pytest.approx(table.lookup(v))
    again = ControlTable.load(table.save(tmp_path / "t.json"))
    assert again.lookup(v) == pytest.approx(table.lookup(v))
