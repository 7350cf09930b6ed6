"""The paper reproduction (crane_env.paper): every figure is written, the summary is physically sensible."""

from __future__ import annotations

import csv
import itertools
import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("matplotlib")
pytest.importorskip("tqdm")

from crane_env import LoadParams, paper

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
RHO_AIR, G = 1.225, 9.81


@pytest.fixture(scope="module")
def reproduction(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    out = tmp_path_factory.mktemp("paper")
    return out, paper.run_all(out, progress=False)


@pytest.fixture(scope="module")
def csv_rows(reproduction: tuple[Path, dict]) -> list[dict]:
    out, _ = reproduction
    with (out / "summary.csv").open(newline="") as fh:
        reader = csv.DictReader(fh)
        assert tuple(reader.fieldnames or ()) == paper.SUMMARY_COLUMNS
        return list(reader)


def _num(row: dict, key: str) -> float:
    return float(row[key])


def test_every_figure_is_a_real_png(reproduction: tuple[Path, dict]) -> None:
    out, result = reproduction
    expected = paper.expected_figures()
    assert len(expected) == 14
    for name in expected:
        path = out / name
        assert path.is_file(), name
        data = path.read_bytes()
        assert data[:8] == PNG_MAGIC, name
        assert len(data) > 10_000, f"{name} is only {len(data)} bytes"
    written = sorted(p.name for p in result["files"])
    assert written == sorted(expected + ["summary.csv", "summary.md"])
    assert sorted(p.name for p in out.iterdir()) == written


def test_csv_has_one_row_per_run(csv_rows: list[dict], reproduction: tuple[Path, dict]) -> None:
    _, result = reproduction
    assert len(csv_rows) == len(result["rows"]) == 20
    by_scenario = {
        s: [r for r in csv_rows if r["scenario"] == s] for s in ("planar", "rotational", "spatial")
    }
    for rows in by_scenario.values():
        # one shared no-wind run, then 10/20 m/s with both area modes, absolute wind toward +x
        assert [(r["wind_speed_m_s"], r["area_mode"]) for r in rows] == [
            ("0", "n/a"),
            ("10", "variable"),
            ("10", "fixed"),
            ("20", "variable"),
            ("20", "fixed"),
        ]
        assert {r["wind_model"] for r in rows} == {"absolute"}
        assert all(_num(r, "duration_s") == 20 for r in rows)
    cycle = [r for r in csv_rows if r["scenario"] == "work_cycle"]
    assert [(r["wind_speed_m_s"], r["wind_direction"]) for r in cycle] == [
        ("0", "none"),
        ("10", "+x"),
        ("20", "+x"),
        ("10", "+y"),
        ("20", "+y"),
    ]
    assert {r["wind_model"] for r in cycle} == {"relative"}
    assert all(_num(r, "duration_s") == 90 for r in cycle)
    assert {r["failure"] for r in csv_rows} == {"none"}


def test_no_wind_means_no_force_with_absolute_wind(csv_rows: list[dict]) -> None:
    calm = [r for r in csv_rows if r["wind_model"] == "absolute" and _num(r, "wind_speed_m_s") == 0]
    assert len(calm) == 3
    for r in calm:
        assert _num(r, "max_wind_force_N") == 0.0
        assert _num(r, "max_effective_area_m2") == 0.0


def test_still_air_drag_of_the_moving_load_is_small(csv_rows: list[dict]) -> None:
    cycle = {(r["wind_speed_m_s"], r["wind_direction"]): r for r in csv_rows if r["scenario"] == "work_cycle"}
    still = _num(cycle[("0", "none")], "max_wind_force_N")
    assert 0.0 < still < 0.2 * _num(cycle[("10", "+x")], "max_wind_force_N")
    for direction in ("+x", "+y"):
        assert _num(cycle[("20", direction)], "max_wind_force_N") > _num(
            cycle[("10", direction)], "max_wind_force_N"
        )


def test_fixed_area_force_scales_with_the_square_of_the_speed(csv_rows: list[dict]) -> None:
    load = LoadParams()
    area0 = load.width * load.height  # the wind toward +x sees the b×c face of the unrotated box
    for scenario in ("planar", "rotational", "spatial"):
        fixed = {
            r["wind_speed_m_s"]: r
            for r in csv_rows
            if r["scenario"] == scenario and r["area_mode"] == "fixed"
        }
        f10, f20 = _num(fixed["10"], "max_wind_force_N"), _num(fixed["20"], "max_wind_force_N")
        assert f20 / f10 == pytest.approx(4.0, rel=0.2)
        assert f10 == pytest.approx(0.5 * RHO_AIR * load.drag_coefficient * area0 * 10.0**2, rel=1e-4)
        assert _num(fixed["10"], "max_effective_area_m2") == pytest.approx(area0, rel=1e-6)


def test_angles_and_areas_are_physical(csv_rows: list[dict]) -> None:
    load = LoadParams()
    a, b, c = load.length, load.width, load.height
    largest_projection = math.sqrt((a * b) ** 2 + (a * c) ** 2 + (b * c) ** 2)
    smallest_face = min(a * b, a * c, b * c)
    for r in csv_rows:
        assert 0.0 < _num(r, "max_sway_deg") < 45.0
        assert 0.0 <= _num(r, "residual_sway_deg") <= _num(r, "max_sway_deg") + 1e-9
        area = _num(r, "max_effective_area_m2")
        assert area <= largest_projection + 1e-6
        if r["area_mode"] != "n/a":
            assert area >= smallest_face - 1e-6
            force = _num(r, "max_wind_force_N")
            # drag can never exceed the largest projection at the largest possible air speed of these runs
            speed = _num(r, "wind_speed_m_s") + 5.0
            assert 0.0 < force < 0.5 * RHO_AIR * load.drag_coefficient * largest_projection * speed**2
            # the wind is far too weak to lift a 7 t load: the sway stays pendulum-sized
            assert force < 0.1 * load.mass * G


def test_variable_area_differs_from_fixed(reproduction: tuple[Path, dict]) -> None:
    _, result = reproduction
    diffs = result["force_differences"]
    assert [(d["variant"], d["wind_speed_m_s"]) for d in diffs] == list(paper.PAPER_FORCE_DIFFERENCES)
    for d in diffs:
        assert d["paper_N"] == paper.PAPER_FORCE_DIFFERENCES[(d["variant"], d["wind_speed_m_s"])]
        assert d["ours_N"] > 0.0
        assert d["ours_over_paper"] == pytest.approx(d["ours_N"] / d["paper_N"])
        assert 0.0 <= d["time_of_max_s"] <= paper.PENDULUM_DURATION
    by_key = {(d["variant"], d["wind_speed_m_s"]): d["ours_N"] for d in diffs}
    for variant in ("planar", "rotational", "spatial"):
        # the absolute-wind drag is quadratic in the speed for any orientation history
        assert by_key[(variant, 20.0)] > by_key[(variant, 10.0)]
    # a swinging, rotating load exposes more extra area than a planar swing, as the paper says
    assert by_key[("planar", 20.0)] < by_key[("rotational", 20.0)] < by_key[("spatial", 20.0)]


def test_markdown_reports_the_computed_numbers(reproduction: tuple[Path, dict]) -> None:
    out, result = reproduction
    text = (out / "summary.md").read_text(encoding="utf-8")
    assert "## Paper's stated wind-force differences" in text
    for d in result["force_differences"]:
        assert (
            f"| {d['variant']} | {d['wind_speed_m_s']:g} | {d['paper_N']:.0f} | {d['ours_N']:.1f} |" in text
        )
    for name in paper.expected_figures():
        assert f"`{name}`" in text
    assert text.count("| work_cycle |") == 5


def test_percent_variation_definition() -> None:
    t = np.linspace(0.0, 10.0, 101)
    calm = np.stack([2.0 - t, np.sin(t), np.full_like(t, 3.0)], axis=1)  # x crosses 0, z never moves
    wind = calm + 0.1
    pv = paper.percent_variation(wind, calm)
    np.testing.assert_allclose(pv[:, 0], 100 * 0.1 / 10.0)
    np.testing.assert_allclose(pv[:, 1], 100 * 0.1 / np.max(np.abs(np.sin(t))))
    assert np.all(np.isnan(pv[:, 2]))
    # cut to the shorter run
    assert paper.percent_variation(wind[:50, 0], calm[:, 0]).shape == (50,)


def test_box_vertices() -> None:
    load = LoadParams()
    com = np.array([1.0, -2.0, 3.0])
    verts = paper.box_vertices(com, (0.0, 0.0, 0.0), load)
    assert verts.shape == (8, 3)
    np.testing.assert_allclose(verts.mean(axis=0), com)
    np.testing.assert_allclose(verts.max(axis=0) - verts.min(axis=0), [load.length, load.width, load.height])
    rotated = paper.box_vertices(com, (0.3, -0.2, 1.1), load)
    np.testing.assert_allclose(rotated.mean(axis=0), com)
    # rigid: the edge lengths of the faces are preserved
    for i, j in itertools.combinations(range(8), 2):
        np.testing.assert_allclose(
            np.linalg.norm(rotated[i] - rotated[j]), np.linalg.norm(verts[i] - verts[j])
        )


def test_parser() -> None:
    parser = paper.build_parser()
    args = parser.parse_args([])
    assert (args.out, args.method, args.no_progress) == (Path("figures"), "accurate", False)
    args = parser.parse_args(["--out", "somewhere", "--method", "rk4", "--no-progress"])
    assert (args.out, args.method, args.no_progress) == (Path("somewhere"), "rk4", True)
    for bad in (["--quick"], ["--method", "euler"]):
        with pytest.raises(SystemExit):
            parser.parse_args(bad)


def test_main_forwards_the_options(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    calls = []

    def fake_run_all(out_dir: Path, method: str = "accurate", progress: bool = True) -> dict:
        calls.append((out_dir, method, progress))
        return {"files": [], "runtime_s": 0.0, "force_differences": []}

    monkeypatch.setattr(paper, "run_all", fake_run_all)
    assert paper.main(["--out", str(tmp_path), "--no-progress"]) == 0
    assert paper.main(["--out", str(tmp_path), "--method", "rk4"]) == 0
    assert calls == [(tmp_path, "accurate", False), (tmp_path, "rk4", True)]


def test_run_all_rejects_unknown_method(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="method"):
        paper.run_all(tmp_path, method="paper", progress=False)
