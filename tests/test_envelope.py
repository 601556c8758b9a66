"""The omnidirectional envelope (pushlab.campaign.envelope): the sweep's directions, the
neighbour check that finds a collapsed direction, the plot, and bad input."""

from __future__ import annotations

import pytest

from pushlab.campaign.envelope import NEIGHBOUR_FLOOR, envelope_rows, plot_envelope, sweep_directions


def test_the_sweep_covers_the_right_half_plane_both_ends_included() -> None:
    assert sweep_directions(45) == [0.0, -45.0, -90.0, -135.0, 180.0]
    assert len(sweep_directions(10)) == 19
    with pytest.raises(ValueError, match="divide 180"):
        sweep_directions(7)


def _search(direction_deg: float, robust: float, mass_kg: float = 75.0) -> dict:
    return {"direction_deg": direction_deg, "max_impulse_kgms": robust + 1.0,
            "robust_max_impulse_kgms": robust, "max_impulse_per_mass_mps": (robust + 1.0) / mass_kg,
            "capped": False}


def test_a_direction_far_below_its_neighbours_is_flagged() -> None:
    rows = envelope_rows([_search(180, 50), _search(0, 70), _search(-90, 30), _search(-45, 80),
                          _search(-135, 60)])
    assert [r["direction_deg"] for r in rows] == [0, -45, -90, -135, 180]
    side = rows[2]
    assert side["neighbour_ratio"] == pytest.approx(30 / 70, abs=1e-4)
    assert side["neighbour_ratio"] < NEIGHBOUR_FLOOR
    assert rows[1]["neighbour_ratio"] > 1 and rows[0]["neighbour_ratio"] is None
    assert side["robust_max_impulse_per_mass_mps"] == pytest.approx(30 / 75, abs=1e-6)


def test_the_plot_is_written_atomically(tmp_path) -> None:
    rows = envelope_rows([_search(d, 50) for d in sweep_directions(45)])
    path = plot_envelope(rows, "mixed", tmp_path / "figs" / "envelope_mixed.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in path.parent.iterdir()) == ["envelope_mixed.png"]


@pytest.mark.parametrize(("args", "named"), [
    (["--step-deg", "7"], "7"), (["--strategy", "nope"], "nope"), (["--grid", "-1"], "-1")])
def test_bad_input_exits_2_naming_it(run_cli, tmp_path, args, named) -> None:
    code, stderr = run_cli("envelope", *args, "--out", str(tmp_path / "o"), "--figures", str(tmp_path / "f"))
    assert code == 2 and named in stderr and len(stderr.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists() and not (tmp_path / "f").exists()
